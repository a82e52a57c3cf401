// Extension crvios.pose_first/1 (pose_first.h): with the split on, add_frame
// leaves at most one frame's back-end work waiting, solve_pending does it,
// an add_frame with work waiting does that work first, and solving each
// frame at once runs the computation of the split off. A plugin without the
// extension passes: the host does its frames whole.
#include <algorithm>
#include <cmath>
#include <cstddef>

#include "subject.hpp"

namespace crvios::conformance {

namespace {

constexpr double kSeconds = 3.0;
static_assert(kSeconds <= kLongestImageStreamSeconds, "frames the suite does not prerender");
constexpr size_t kSkipEvery = 5;         // every 5th waiting frame is left for the next add_frame to solve
// The same computation, but a solve capped in CPU time (vins's and okvis's
// solver_time_ms) may stop at another iteration in the other instance on a
// slow build: 8.5e-5 m seen for vins under the sanitizers, 0 without. A
// split that gave the front-end's pose instead of the solved one would be
// off by millimetres or more.
constexpr double kStateTolerance_m = 1e-3;

bool pose_of(const plugin_host::EstimatorInstance& e, crvios_state& out) {
  out = crvios_state{};
  out.struct_size = sizeof out;
  return e.get_state(out) == CRVIOS_OK && (out.flags & CRVIOS_STATE_POSE_VALID) != 0;
}

}  // namespace

Verdict check_estimator_pose_first(const PluginRef& ref, const Options& options) {
  auto lib = load_library(ref.path);
  Findings f;
  auto split = make_estimator(*lib, ref.id);
  const auto* ext = static_cast<const crvios_pose_first_ext*>(split.get_extension(CRVIOS_EXT_POSE_FIRST));
  if (ext == nullptr) return {Outcome::Pass, "no " CRVIOS_EXT_POSE_FIRST ": frames are done whole", nullptr};
  if (ext->struct_size < offsetof(crvios_pose_first_ext, solve_pending) + sizeof ext->solve_pending ||
      ext->set_split == nullptr || ext->pending_frames == nullptr || ext->solve_pending == nullptr) {
    f.fail(CRVIOS_EXT_POSE_FIRST " table with struct_size " + std::to_string(ext->struct_size) + " or a NULL function");
    return f.verdict("");
  }
  const crvios_estimator* raw = split.raw();
  f.expect_status("set_split before start", ext->set_split(raw, 1), CRVIOS_OK);
  f.expect_status("start", split.start(), CRVIOS_OK);
  f.expect_status("set_split after start", ext->set_split(raw, 0), CRVIOS_ERR_BAD_STATE);
  f.expect_status("solve_pending before any frame", ext->solve_pending(raw), CRVIOS_NOT_READY);
  auto whole = make_estimator(*lib, ref.id);
  f.expect_status("start (the estimator without the split)", whole.start(), CRVIOS_OK);
  if (f.failed()) return f.verdict("");

  SyntheticStream s(suite_calibration(), kSeconds, options.seed);
  size_t waited = 0, left = 0, compared = 0;
  double worst_m = 0.0;
  for (const auto& item : s.items()) {
    if (!item.is_frame) {
      const crvios_imu_sample& sample = s.imu()[item.index];
      if (split.add_imu(sample) < 0 || whole.add_imu(sample) < 0) f.fail("add_imu refused");
      continue;
    }
    const crvios_frame& frame = s.frame(item.index);
    const int32_t rc_split = split.add_frame(frame), rc_whole = whole.add_frame(frame);
    if (rc_split < 0 || rc_whole < 0) {
      f.fail("add_frame refused at frame " + std::to_string(item.index) + ": " +
             plugin_host::status_name(rc_split < 0 ? rc_split : rc_whole));
      break;
    }
    const uint32_t pending = ext->pending_frames(raw);
    if (pending > 1) f.fail("pending_frames " + std::to_string(pending) + " after one add_frame");
    if (pending == 0) continue;
    ++waited;
    crvios_state front;
    if (!pose_of(split, front)) f.fail("no pose while the back-end work of frame " + std::to_string(item.index) + " waits");
    if (waited % kSkipEvery == 0) {
      ++left;  // the next add_frame does it first
      continue;
    }
    f.expect_status("solve_pending", ext->solve_pending(raw), CRVIOS_OK);
    if (ext->pending_frames(raw) != 0) f.fail("frames still waiting after solve_pending");
    f.expect_status("solve_pending with nothing waiting", ext->solve_pending(raw), CRVIOS_NOT_READY);
    crvios_state a, b;
    if (pose_of(split, a) && pose_of(whole, b)) {
      ++compared;
      for (int k = 0; k < 3; ++k) worst_m = std::max(worst_m, std::abs(a.p_w_i[k] - b.p_w_i[k]));
    }
  }
  if (worst_m > kStateTolerance_m)
    f.fail("solved at once, the split estimator's positions differ from the whole frames' by up to " +
           std::to_string(worst_m) + " m");
  if (waited > 0 && compared == 0) f.fail("no pose to compare after solve_pending");
  return f.verdict(std::to_string(waited) + " frames left back-end work (" + std::to_string(left) +
                   " done by the next add_frame); " + std::to_string(compared) +
                   " states solved at once within " + std::to_string(worst_m) + " m of the whole frames'");
}

}  // namespace crvios::conformance
