#include "crvios/common/plugin/state_out.hpp"

#include <cstddef>

namespace crvios::common::plugin {

void fill_state(const StateEstimate& estimate, crvios_state& out) {
  const NavState& e = estimate.state;
  out.t_ns = e.t_ns;
  for (int k = 0; k < 3; ++k) {
    out.p_w_i[k] = e.p_w_i[k];
    out.v_w_i[k] = e.v_w_i[k];
    out.bias_gyro[k] = e.b_g[k];
    out.bias_accel[k] = e.b_a[k];
  }
  const Eigen::Quaterniond q = e.q_w_i.normalized();
  out.q_w_i[0] = q.x();
  out.q_w_i[1] = q.y();
  out.q_w_i[2] = q.z();
  out.q_w_i[3] = q.w();
  out.flags = CRVIOS_STATE_POSE_VALID | CRVIOS_STATE_VELOCITY_VALID | CRVIOS_STATE_BIASES_VALID;
  if (estimate.pose_covariance) {
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) out.covariance_pose[6 * r + c] = (*estimate.pose_covariance)(r, c);
    out.flags |= CRVIOS_STATE_COVARIANCE_VALID;
  }
  // Only as far as the caller's struct reaches (an older host's is shorter).
  if (estimate.nav_covariance && out.struct_size >= offsetof(crvios_state, covariance_nav) + sizeof out.covariance_nav) {
    for (int r = 0; r < 15; ++r)
      for (int c = 0; c < 15; ++c) out.covariance_nav[15 * r + c] = (*estimate.nav_covariance)(r, c);
    out.flags |= CRVIOS_STATE_NAV_COVARIANCE_VALID;
  }
}

crvios_frame_stats blank_frame_stats(int64_t t_ns) {
  crvios_frame_stats s{};
  s.struct_size = sizeof s;
  s.t_ns = t_ns;
  s.features_detected = s.features_tracked = s.features_stereo_matched = s.features_used = -1;
  s.window_states = s.iterations = -1;
  s.frontend_ns = s.backend_ns = -1;
  return s;
}

void add_tracker_stats(const TrackerStats& tracker, bool stereo, crvios_frame_stats& out) {
  out.features_detected = tracker.detected;
  out.features_tracked = tracker.tracked;
  out.features_stereo_matched = stereo ? tracker.stereo_matched : -1;
}

}  // namespace crvios::common::plugin
