#include "child.hpp"

#include "crvios/core/json/nesting.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <exception>
#include <stdexcept>

namespace crvios::conformance {

namespace {

void write_all(int fd, const std::string& s) {
  size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<size_t>(n);
  }
}

[[noreturn]] void child_main(const std::function<Verdict()>& body, int fd) {
  ::dup2(STDERR_FILENO, STDOUT_FILENO);
  // Handlers inherited from the parent (a test framework's, a sanitizer's)
  // would turn a plugin's crash into something else: let it kill the child.
  for (const int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGTRAP}) ::signal(sig, SIG_DFL);
  Verdict v;
  try {
    v = body();
  } catch (const std::exception& e) {
    v = {Outcome::Fail, std::string("exception: ") + e.what(), nullptr};
  } catch (...) {
    v = {Outcome::Fail, "unknown exception", nullptr};
  }
  nlohmann::json j = {{"outcome", static_cast<int>(v.outcome)}, {"message", v.message}, {"data", v.data}};
  write_all(fd, j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  ::close(fd);
  // No static destructors, no atexit handlers of the parent's state.
  ::_exit(0);
}

}  // namespace

Verdict run_in_child(const std::function<Verdict()>& body, double timeout_s, double* seconds) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(clock::now() - t0).count(); };
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    ::close(fds[0]);
    child_main(body, fds[1]);
  }
  ::close(fds[1]);

  std::string text;
  bool timed_out = false;
  char buffer[4096];
  for (;;) {
    const double left = timeout_s - elapsed();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left * 1000.0) + 1);
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) continue;  // re-evaluates the remaining time
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // EOF: the child closed its end (exited or crashed)
    text.append(buffer, static_cast<size_t>(n));
  }
  ::close(fds[0]);

  int status = 0;
  if (timed_out) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    if (seconds) *seconds = elapsed();
    char msg[96];
    std::snprintf(msg, sizeof msg, "no answer within %.1f s (killed)", timeout_s);
    return {Outcome::Timeout, msg, nullptr};
  }
  // EOF came: the child is exiting; wait for it, but not forever.
  for (;;) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) break;
    if (elapsed() > timeout_s) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      if (seconds) *seconds = elapsed();
      return {Outcome::Timeout, "child closed its pipe but did not exit (killed)", nullptr};
    }
    ::usleep(1000);
  }
  if (seconds) *seconds = elapsed();
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return {Outcome::Crash, std::string("killed by signal ") + std::to_string(sig) + " (" + strsignal(sig) + ")",
            nullptr};
  }
  if (const auto deep = core::find_json_too_deep(text))
    return {Outcome::Crash, "child reported a result nested too deep: " + deep->str(), nullptr};
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    Verdict v;
    v.outcome = static_cast<Outcome>(j.at("outcome").get<int>());
    v.message = j.at("message").get<std::string>();
    v.data = j.at("data");
    return v;
  } catch (const std::exception&) {
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return {Outcome::Crash, "child exited with status " + std::to_string(code) + " without reporting a result",
            nullptr};
  }
}

}  // namespace crvios::conformance
