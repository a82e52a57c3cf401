#include "stress.hpp"

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

extern char** environ;

namespace crvios::resources {

bool executable_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return false;
  std::istringstream dirs(path);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;
    if (access((dir + "/" + name).c_str(), X_OK) == 0) return true;
  }
  return false;
}

StressLoad::StressLoad(const std::string& method, double load_percent, unsigned cores)
    : method_(method), load_percent_(load_percent), cores_(cores == 0 ? 1 : cores) {
  if (method_ == "stress-ng" && !executable_on_path("stress-ng")) {
    std::cerr << "crvios: warning: stress-ng is not installed (Debian package stress-ng); "
                 "using the host's own load threads for the stress windows\n";
    method_ = "threads";
  }
}

StressLoad::~StressLoad() { stop(); }

void StressLoad::busy_loop(unsigned core) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(core, &set);
  pthread_setaffinity_np(pthread_self(), sizeof set, &set);  // best effort: an unpinned load still loads
  // Duty cycle over 20 ms slices: busy for load_percent of each slice.
  using clock = std::chrono::steady_clock;
  const auto slice = std::chrono::microseconds(20000);
  const auto busy = std::chrono::microseconds(static_cast<long>(std::lround(20000.0 * load_percent_ / 100.0)));
  volatile double sink = 1.0;
  while (!stop_requested_.load(std::memory_order_relaxed)) {
    const auto begin = clock::now();
    while (clock::now() - begin < busy) sink = sink * 1.0000001 + 1e-9;
    const auto left = slice - (clock::now() - begin);
    if (left > std::chrono::microseconds(0)) std::this_thread::sleep_for(left);
  }
}

void StressLoad::start(double duration_s) {
  if (running_) return;
  running_ = true;
  if (method_ == "stress-ng") {
    const std::string n = std::to_string(cores_);
    const std::string load = std::to_string(static_cast<int>(std::lround(load_percent_)));
    const std::string timeout = std::to_string(static_cast<long>(std::ceil(duration_s)) + 1) + "s";
    std::vector<std::string> args{"stress-ng", "--cpu", n, "--cpu-load", load, "--timeout", timeout, "--quiet"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = -1;
    if (posix_spawnp(&pid, "stress-ng", nullptr, nullptr, argv.data(), environ) == 0) {
      child_ = pid;
      return;
    }
    std::cerr << "crvios: warning: could not start stress-ng; using load threads\n";
    method_ = "threads";
  }
  stop_requested_ = false;
  for (unsigned c = 0; c < cores_; ++c) threads_.emplace_back([this, c] { busy_loop(c); });
}

void StressLoad::stop() {
  if (!running_) return;
  running_ = false;
  if (child_ > 0) {
    kill(child_, SIGTERM);
    int status = 0;
    waitpid(child_, &status, 0);
    child_ = -1;
  }
  stop_requested_ = true;
  for (auto& t : threads_) t.join();
  threads_.clear();
}

}  // namespace crvios::resources
