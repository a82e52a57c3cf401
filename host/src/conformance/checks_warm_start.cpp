// Extension crvios.warm_start/1 (warm_start.h): a plugin that has it starts
// from the given state, in the given world frame, and refuses bad states
// with a status. A plugin without it passes: it cold-starts, as the host
// then expects.
#include <cmath>
#include <cstring>
#include <limits>

#include "subject.hpp"

namespace crvios::conformance {

namespace {

constexpr double kStartSeconds = 0.5;  // at rest in the synthetic stream (the first second)
constexpr double kFeedSeconds = 0.9;   // still at rest
constexpr double kYaw = 1.0;           // rad: a world frame no initializer would pick
constexpr double kPosition[3] = {10.0, -5.0, 2.0};
constexpr double kPositionTolerance_m = 0.05;
constexpr double kYawTolerance_rad = 0.02;

const crvios_warm_start_ext* extension_of(const plugin_host::EstimatorInstance& e) {
  return static_cast<const crvios_warm_start_ext*>(e.get_extension(CRVIOS_EXT_WARM_START));
}

/// The pose the check gives: at rest, level, yawed by kYaw, away from the origin.
crvios_warm_state given_state(int64_t t_ns) {
  crvios_warm_state s{};
  s.struct_size = sizeof s;
  s.t_ns = t_ns;
  for (int k = 0; k < 3; ++k) s.p_w_i[k] = kPosition[k];
  s.q_w_i[2] = std::sin(0.5 * kYaw);
  s.q_w_i[3] = std::cos(0.5 * kYaw);
  for (int k = 0; k < 15; ++k) s.covariance[16 * k] = k < 3 ? 1e-4 : k < 6 ? 0.0 : k < 9 ? 1e-3 : k < 12 ? 1e-6 : 1e-3;
  s.flags = CRVIOS_WARM_START_COVARIANCE_VALID;
  return s;
}

double yaw_of(const double q[4]) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

}  // namespace

Verdict check_estimator_warm_start(const PluginRef& ref, const Options& options) {
  auto lib = load_library(ref.path);
  Findings f;
  auto e = make_estimator(*lib, ref.id);
  const crvios_warm_start_ext* ext = extension_of(e);
  if (ext == nullptr) return {Outcome::Pass, "no " CRVIOS_EXT_WARM_START ": restarts are cold starts", nullptr};
  if (ext->struct_size < sizeof *ext || ext->warm_start == nullptr) {
    f.fail(CRVIOS_EXT_WARM_START " table with struct_size " + std::to_string(ext->struct_size) +
           " or a NULL warm_start");
    return f.verdict("");
  }
  SyntheticStream s(suite_calibration(), kFeedSeconds + 0.1, options.seed);
  const crvios_estimator* raw = e.raw();
  // The first frame at or after kStartSeconds, and the last IMU sample at or before it.
  size_t first_frame = 0;
  while (first_frame < s.frame_times().size() &&
         s.frame_times()[first_frame] < s.t0_ns() + static_cast<int64_t>(kStartSeconds * 1e9))
    ++first_frame;
  const int64_t t_ns = s.frame_times()[first_frame];
  const crvios_warm_state good = given_state(t_ns);
  f.expect_status("warm_start before start", ext->warm_start(raw, &good), CRVIOS_ERR_BAD_STATE);
  f.expect_status("start", e.start(), CRVIOS_OK);

  f.expect_status("warm_start(NULL)", ext->warm_start(raw, nullptr), CRVIOS_ERR_INVALID_ARGUMENT);
  crvios_warm_state bad = good;
  bad.struct_size = 16;
  f.expect_status("warm_start with struct_size 16", ext->warm_start(raw, &bad), CRVIOS_ERR_INVALID_ARGUMENT);
  bad = good;
  bad.q_w_i[3] *= 1.1;
  f.expect_status("warm_start with a quaternion of norm 1.1", ext->warm_start(raw, &bad), CRVIOS_ERR_INVALID_ARGUMENT);
  bad = good;
  bad.p_w_i[1] = std::numeric_limits<double>::quiet_NaN();
  f.expect_status("warm_start with a NaN position", ext->warm_start(raw, &bad), CRVIOS_ERR_INVALID_ARGUMENT);
  bad = good;
  bad.covariance[1] = 1.0;  // not symmetric
  f.expect_status("warm_start with an asymmetric covariance", ext->warm_start(raw, &bad), CRVIOS_ERR_INVALID_ARGUMENT);
  if (f.failed()) return f.verdict("");
  f.expect_status("warm_start", ext->warm_start(raw, &good), CRVIOS_OK);
  f.expect_status("second warm_start", ext->warm_start(raw, &good), CRVIOS_ERR_BAD_STATE);

  // The stream from the last IMU sample at or before t_ns on, as the host gives it.
  size_t begin = 0;
  for (size_t k = 0; k < s.items().size(); ++k) {
    const auto& it = s.items()[k];
    if (!it.is_frame && s.imu()[it.index].t_ns <= t_ns) begin = k;
  }
  bool have_pose = false;
  crvios_state first{};
  for (size_t k = begin; k < s.items().size() && !have_pose; ++k) {
    const auto& it = s.items()[k];
    if (!it.is_frame) {
      f.expect_status("add_imu", e.add_imu(s.imu()[it.index]), CRVIOS_OK);
      continue;
    }
    if (s.frame_times()[it.index] < t_ns) continue;
    const int32_t rc = e.add_frame(s.frame(it.index));
    if (rc < 0) f.fail("add_frame after the warm start: " + plugin_host::status_name(rc));
    crvios_state st{};
    st.struct_size = sizeof st;
    if (e.get_state(st) == CRVIOS_OK && (st.flags & CRVIOS_STATE_POSE_VALID) != 0) {
      first = st;
      have_pose = true;
    }
  }
  if (!have_pose) {
    f.fail("no pose within " + std::to_string(kFeedSeconds - kStartSeconds) + " s of the warm start");
    return f.verdict("");
  }
  double distance = 0;
  for (int k = 0; k < 3; ++k) distance += (first.p_w_i[k] - kPosition[k]) * (first.p_w_i[k] - kPosition[k]);
  distance = std::sqrt(distance);
  const double yaw_error = std::abs(std::remainder(yaw_of(first.q_w_i) - kYaw, 2.0 * M_PI));
  if (distance > kPositionTolerance_m)
    f.fail("first pose after the warm start " + std::to_string(distance) + " m from the given position (at rest)");
  if (yaw_error > kYawTolerance_rad)
    f.fail("first pose after the warm start " + std::to_string(yaw_error) + " rad of yaw from the given one");
  return f.verdict("bad states refused with INVALID_ARGUMENT; the first pose is at the given one (" +
                   std::to_string(distance) + " m, " + std::to_string(yaw_error) + " rad of yaw)");
}

}  // namespace crvios::conformance
