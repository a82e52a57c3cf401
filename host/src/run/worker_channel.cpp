#include <sys/socket.h>
#include <sys/time.h>
#include <sys/uio.h>

#include <algorithm>
#include <cerrno>
#include <ctime>

#include "run/worker_protocol.hpp"

namespace crvios::run::worker {

int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

Channel::Status Channel::send(const void* header, size_t header_size, const std::vector<uint8_t>& payload,
                              const std::vector<uint8_t>& before) const {
  iovec parts[3];
  parts[0].iov_base = const_cast<uint8_t*>(before.data());
  parts[0].iov_len = before.size();
  parts[1].iov_base = const_cast<void*>(header);
  parts[1].iov_len = header_size;
  parts[2].iov_base = const_cast<uint8_t*>(payload.data());
  parts[2].iov_len = payload.size();
  size_t skip = 0;
  const size_t total = before.size() + header_size + payload.size();
  while (skip < total) {
    iovec left[3];
    size_t count = 0;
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
    message.msg_iovlen = count;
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

/// One blocking recv into the buffer (a reply, or a batch of requests, in
/// one system call); false on timeout (errno EAGAIN) or a closed socket.
bool Channel::fill(int64_t timeout_ns) {
  if (timeout_ns != socket_timeout_ns_) {
    // SO_RCVTIMEO instead of poll before each recv: one system call less
    // per message; it changes only between the setup and the frame calls.
    timeval tv{};
    if (timeout_ns > 0) {
      tv.tv_sec = static_cast<time_t>(timeout_ns / 1'000'000'000);
      tv.tv_usec = static_cast<suseconds_t>((timeout_ns % 1'000'000'000) / 1000);
      if (tv.tv_sec == 0 && tv.tv_usec == 0) tv.tv_usec = 1;
    }
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    socket_timeout_ns_ = timeout_ns;
  }
  if (begin_ == end_) begin_ = end_ = 0;
  if (buffer_.size() - end_ < 4096) {
    std::copy(buffer_.begin() + static_cast<std::ptrdiff_t>(begin_), buffer_.begin() + static_cast<std::ptrdiff_t>(end_),
              buffer_.begin());
    end_ -= begin_;
    begin_ = 0;
    if (buffer_.size() - end_ < 4096) buffer_.resize(std::max<size_t>(65536, buffer_.size() * 2));
  }
  for (;;) {
    const ssize_t n = recv(fd_, buffer_.data() + end_, buffer_.size() - end_, 0);
    if (n > 0) {
      end_ += static_cast<size_t>(n);
      return true;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) errno = EAGAIN;
    else errno = 0;
    return false;
  }
}

Channel::Status Channel::receive(void* out, size_t size, int64_t timeout_ns) {
  auto* p = static_cast<uint8_t*>(out);
  size_t got = 0;
  while (got < size) {
    if (begin_ == end_ && !fill(timeout_ns)) return errno == EAGAIN ? Status::Timeout : Status::Closed;
    const size_t n = std::min(size - got, end_ - begin_);
    std::copy(buffer_.begin() + static_cast<std::ptrdiff_t>(begin_),
              buffer_.begin() + static_cast<std::ptrdiff_t>(begin_ + n), p + got);
    begin_ += n;
    got += n;
  }
  return Status::Ok;
}

}  // namespace crvios::run::worker
