// A one-line progress display on stderr (frames done, rate, ETA) for long
// runs, shown only when stderr is a terminal.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <string>

namespace crvios::run {

class Progress {
 public:
  /// `total` frames expected (0 = unknown). Shown only if `enabled` and
  /// `stream` is a terminal.
  Progress(size_t total, bool enabled, std::FILE* stream = stderr);
  ~Progress();
  bool active() const { return active_; }
  /// Redraws at most 5 times a second.
  void update(size_t frames_done);
  /// Clears the line.
  void finish();

  /// The text shown for `done` frames after `elapsed_s` (for tests).
  static std::string line(size_t done, size_t total, double elapsed_s);

 private:
  size_t total_;
  bool active_;
  std::FILE* stream_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  bool drawn_ = false;
};

}  // namespace crvios::run
