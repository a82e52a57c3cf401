#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>

#include <cerrno>
#include <ctime>

#include "run/worker_protocol.hpp"

namespace crvios::run::worker {

int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

Channel::Status Channel::send(const void* header, size_t header_size, const std::vector<uint8_t>& payload) const {
  iovec parts[2];
  parts[0].iov_base = const_cast<void*>(header);
  parts[0].iov_len = header_size;
  parts[1].iov_base = const_cast<uint8_t*>(payload.data());
  parts[1].iov_len = payload.size();
  size_t skip = 0;
  const size_t total = header_size + payload.size();
  while (skip < total) {
    iovec left[2];
    int count = 0;
    size_t offset = skip;
    for (const iovec& part : parts) {
      if (offset >= part.iov_len) {
        offset -= part.iov_len;
        continue;
      }
      left[count].iov_base = static_cast<uint8_t*>(part.iov_base) + offset;
      left[count].iov_len = part.iov_len - offset;
      offset = 0;
      ++count;
    }
    msghdr message{};
    message.msg_iov = left;
    message.msg_iovlen = static_cast<size_t>(count);
    // MSG_NOSIGNAL: a dead peer is an answer (Closed), not a SIGPIPE that
    // would take the host down with it.
    const ssize_t n = sendmsg(fd_, &message, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Status::Closed;
    }
    skip += static_cast<size_t>(n);
  }
  return Status::Ok;
}

Channel::Status Channel::receive(void* out, size_t size, int64_t deadline_ns) const {
  auto* p = static_cast<uint8_t*>(out);
  size_t got = 0;
  while (got < size) {
    int wait_ms = -1;
    if (deadline_ns >= 0) {
      const int64_t left = deadline_ns - monotonic_ns();
      if (left <= 0) return Status::Timeout;
      wait_ms = static_cast<int>((left + 999'999) / 1'000'000);
    }
    pollfd pfd{fd_, POLLIN, 0};
    const int ready = poll(&pfd, 1, wait_ms);
    if (ready < 0) {
      if (errno == EINTR) continue;
      return Status::Closed;
    }
    if (ready == 0) continue;  // the deadline check above decides
    const ssize_t n = recv(fd_, p + got, size - got, 0);
    if (n == 0) return Status::Closed;
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      return Status::Closed;
    }
    got += static_cast<size_t>(n);
  }
  return Status::Ok;
}

}  // namespace crvios::run::worker
