#include "crvios/host/run/play_window.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "crvios/host/error.hpp"

namespace crvios::run {

namespace {

std::string seconds(double s) {
  std::ostringstream o;
  o << s;
  return o.str();
}

}  // namespace

PlayRange resolve_play_window(const std::vector<int64_t>& frame_times_ns, const PlayWindow& window,
                              const std::string& what) {
  if (frame_times_ns.empty()) throw InputError(what + ": no frames to play");
  const int64_t first = frame_times_ns.front(), last = frame_times_ns.back();
  const double span_s = 1e-9 * static_cast<double>(last - first);
  const double start = window.start_s.value_or(0.0);
  if (!std::isfinite(start) || start < 0.0)
    throw InputError("--start " + seconds(start) + ": expected seconds >= 0 after the first frame of " + what);
  if (window.duration_s && (!std::isfinite(*window.duration_s) || *window.duration_s <= 0.0))
    throw InputError("--duration " + seconds(*window.duration_s) + ": expected seconds > 0");
  if (start > 0.0 && start >= span_s)
    throw InputError("--start " + seconds(start) + ": beyond the end of " + what + ", whose frames span " +
                     seconds(span_s) + " s");
  const int64_t target = first + static_cast<int64_t>(std::llround(start * 1e9));
  const auto begin = std::lower_bound(frame_times_ns.begin(), frame_times_ns.end(), target);
  PlayRange r;
  r.begin_ns = *begin;
  r.end_ns = last;
  if (window.duration_s) {
    const double wanted = static_cast<double>(r.begin_ns) + *window.duration_s * 1e9;
    if (wanted < static_cast<double>(last)) {
      r.end_ns = r.begin_ns + static_cast<int64_t>(std::llround(*window.duration_s * 1e9));
    } else {
      r.clipped = wanted > static_cast<double>(last);
    }
  }
  const auto end = std::upper_bound(begin, frame_times_ns.end(), r.end_ns);
  r.frames = static_cast<size_t>(end - begin);
  return r;
}

}  // namespace crvios::run
