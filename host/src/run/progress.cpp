#include "crvios/host/run/progress.hpp"

#include <unistd.h>

#include <cmath>

namespace crvios::run {

Progress::Progress(size_t total, bool enabled, std::FILE* stream)
    : total_(total),
      active_(enabled && stream != nullptr && isatty(fileno(stream)) == 1),
      stream_(stream),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { finish(); }

std::string Progress::line(size_t done, size_t total, double elapsed_s) {
  const double rate = elapsed_s > 0 ? static_cast<double>(done) / elapsed_s : 0.0;
  char text[160];
  if (total > 0) {
    const double fraction = static_cast<double>(done) / static_cast<double>(total);
    const double eta = rate > 0 && done < total ? static_cast<double>(total - done) / rate : 0.0;
    std::snprintf(text, sizeof text, "frames %zu/%zu (%.1f%%)  %.1f frames/s  ETA %.0f s", done, total,
                  100.0 * fraction, rate, std::ceil(eta));
  } else {
    std::snprintf(text, sizeof text, "frames %zu  %.1f frames/s", done, rate);
  }
  return text;
}

void Progress::update(size_t frames_done) {
  if (!active_) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && now - last_draw_ < std::chrono::milliseconds(200)) return;
  last_draw_ = now;
  drawn_ = true;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  std::fprintf(stream_, "\r\033[K%s", line(frames_done, total_, elapsed).c_str());
  std::fflush(stream_);
}

void Progress::finish() {
  if (!active_ || !drawn_) return;
  std::fprintf(stream_, "\r\033[K");
  std::fflush(stream_);
  drawn_ = false;
}

}  // namespace crvios::run
