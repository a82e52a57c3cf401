#include "crvios/host/bench/frame_series.hpp"

namespace crvios::bench {

namespace {
double ms(int64_t ns) { return static_cast<double>(ns) * 1e-6; }
}  // namespace

void FrameSeries::on_frame(const run::FrameRecord& r) {
  if (r.outcome != run::FrameOutcome::Processed || r.frame_cpu_ns < 0) return;
  frames_["frame_ms"].push_back(ms(r.frame_cpu_ns));
  if (r.has_stats) {
    const crvios_frame_stats& s = r.stats;
    if (s.frontend_ns >= 0) frames_["frontend_ms"].push_back(ms(s.frontend_ns));
    if (s.backend_ns >= 0) frames_["backend_ms"].push_back(ms(s.backend_ns));
    // An estimator that solves at a lower rate than the camera's (vins at
    // 10 Hz) has two kinds of frame; the median of all frames then says
    // little about either.
    if (s.backend_ns > 0) frames_["backend_frame_ms"].push_back(ms(r.frame_cpu_ns));
    if (s.features_detected >= 0 && s.features_tracked >= 0)
      frames_["features"].push_back(static_cast<double>(s.features_detected + s.features_tracked));
  }
  if (!collect_stages_ || r.stage_ns.size() != stage_names_.size() || r.stage_ns.empty()) return;
  int64_t sum = 0;
  for (size_t k = 0; k < r.stage_ns.size(); ++k) {
    stages_[stage_names_[k]].push_back(ms(r.stage_ns[k]));
    sum += r.stage_ns[k];
  }
  frames_["unattributed_ms"].push_back(ms(r.frame_cpu_ns - sum));
}

}  // namespace crvios::bench
