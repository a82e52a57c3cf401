// Artificial CPU load on all cores for the paper's periodic stress windows:
// either the host's own busy threads or a stress-ng child process.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

namespace crvios::resources {

class StressLoad {
 public:
  /// method "threads" or "stress-ng"; a missing stress-ng falls back to
  /// threads with a warning on stderr.
  StressLoad(const std::string& method, double load_percent, unsigned cores);
  ~StressLoad();
  StressLoad(const StressLoad&) = delete;
  StressLoad& operator=(const StressLoad&) = delete;

  /// Starts the load (no-op when running). duration_s bounds a stress-ng
  /// child in case the host dies without stopping it.
  void start(double duration_s);
  /// Stops the load and joins/reaps what start() created.
  void stop();
  bool running() const { return running_; }
  /// The method actually used ("threads" after a fallback).
  const std::string& method() const { return method_; }

 private:
  void busy_loop(unsigned core);

  std::string method_;
  double load_percent_;
  unsigned cores_;
  bool running_ = false;
  std::atomic<bool> stop_requested_{false};
  std::vector<std::thread> threads_;
  pid_t child_ = -1;
};

/// True when an executable `name` is on PATH.
bool executable_on_path(const std::string& name);

}  // namespace crvios::resources
