#include <crvios/vins/backend/sliding_window.hpp>

#include "feature_tracks.hpp"
#include "window_problem.hpp"
#include "window_state.hpp"

#include <crvios/core/geometry/so3.hpp>
#include <crvios/core/time/cpu_clock.hpp>
#include <crvios/optimization/motion_only.hpp>
#include <crvios/optimization/pose_manifold.hpp>

#include <cmath>
#include <deque>
#include <optional>
#include <stdexcept>

namespace crvios::vins {

using backend::FeatureTracks;
using backend::Prior;
using backend::Slot;
using backend::WindowProblem;

/// A frame track_frame left: its slot time, features and report so far, and its pose.
struct TrackedSlot {
  int64_t t_ns = 0;
  FrameFeatures features;
  WindowReport report;
  common::NavState pose;
};

struct SlidingWindow::Impl {
  WindowOptions options;
  std::shared_ptr<const core::CameraModel> camera;
  Eigen::Isometry3d T_i_c;
  std::array<double, 7> T_i_c_block{};
  Eigen::Vector3d g_w;
  double td_s = 0.0;  ///< t_d, the time-offset block when estimated

  std::vector<Slot> slots;  ///< W + 1, addresses fixed for the window's life
  int count = 0;            ///< slots in use
  FeatureTracks tracks;
  Prior prior;
  std::deque<common::ImuMeasurement> imu;
  bool initialized = false;
  std::optional<common::NavState> warm;  ///< initialize_from's state until the window is solved from it
  int frames_since_attempt = 0;
  int resets = 0;
  std::optional<TrackedSlot> pending;

  int capacity() const { return options.window_size + 1; }
  std::shared_ptr<optimization::ImuPreintegration> preintegrate(int64_t t0_ns, int64_t t1_ns,
                                                                const optimization::ImuBias& bias) const;
  void trim_imu(int64_t t_ns);
  bool second_newest_is_keyframe(int newest, int tracked) const;
  void attempt_initialization(WindowReport& report);
  void start_from_warm(WindowReport& report);
  void optimize(WindowReport& report);
  std::string failure() const;
  void slide(bool keyframe);
  void reset_window(int64_t t_ns, const FrameFeatures& features);
  void remove_outliers();
  /// The new slot's pose from the tracks with depth seen in it.
  common::NavState front_end_pose() const;
  WindowReport finish_frame(int64_t t_ns, const FrameFeatures& features, WindowReport report);
};

SlidingWindow::SlidingWindow(const WindowOptions& options, std::shared_ptr<const core::CameraModel> camera,
                             const Eigen::Isometry3d& T_i_c)
    : impl_(std::make_unique<Impl>()) {
  if (options.window_size < 4) throw std::invalid_argument("vins: window_size must be >= 4");
  if (options.max_iterations < 1) throw std::invalid_argument("vins: max_iterations must be >= 1");
  if (!camera) throw std::invalid_argument("vins: no camera");
  const optimization::ImuNoise& n = options.imu_noise;
  if (!(n.gyro_noise_density > 0 && n.accel_noise_density > 0 && n.gyro_random_walk > 0 && n.accel_random_walk > 0)) {
    throw std::invalid_argument("vins: IMU noise densities must be > 0");
  }
  Impl& s = *impl_;
  s.options = options;
  s.camera = std::move(camera);
  s.T_i_c = T_i_c;
  optimization::set_pose(s.T_i_c_block.data(), T_i_c.translation(), Eigen::Quaterniond(T_i_c.linear()));
  s.g_w = Eigen::Vector3d(0.0, 0.0, -options.gravity);
  s.td_s = options.time_offset_s;
  s.slots.resize(static_cast<size_t>(s.capacity()));
}

SlidingWindow::~SlidingWindow() = default;

void SlidingWindow::add_imu(const common::ImuMeasurement& sample) {
  if (!impl_->imu.empty() && sample.t_ns <= impl_->imu.back().t_ns) return;
  impl_->imu.push_back(sample);
}

std::shared_ptr<optimization::ImuPreintegration> SlidingWindow::Impl::preintegrate(
    int64_t t0_ns, int64_t t1_ns, const optimization::ImuBias& bias) const {
  // A short gap at either end (the IMU stream starting or lagging by a
  // sample, or a slot at stamp + t_d past the newest sample) is bridged by
  // holding the nearest sample.
  return optimization::preintegrate_bridged({imu.begin(), imu.end()}, t0_ns, t1_ns, options.imu_noise, bias);
}

void SlidingWindow::Impl::trim_imu(int64_t t_ns) {
  // Keep the last sample before t_ns: the next interval interpolates at t_ns.
  while (imu.size() >= 2 && imu[1].t_ns <= t_ns) imu.pop_front();
}

bool SlidingWindow::Impl::second_newest_is_keyframe(int newest, int tracked) const {
  if (newest < 2 || tracked < options.min_tracked_for_keyframe) return true;
  const double parallax = tracks.mean_parallax(newest - 2, newest - 1);
  return parallax < 0.0 || parallax >= options.keyframe_parallax;
}

WindowReport SlidingWindow::process_frame(int64_t stamp_ns, const FrameFeatures& stamped) {
  WindowReport report = track_frame_impl(stamp_ns, stamped, false);
  return report;
}

WindowReport SlidingWindow::track_frame(int64_t stamp_ns, const FrameFeatures& stamped) {
  return track_frame_impl(stamp_ns, stamped, true);
}

bool SlidingWindow::has_pending() const { return impl_->pending.has_value(); }

WindowReport SlidingWindow::solve_pending() {
  Impl& s = *impl_;
  if (!s.pending) throw std::logic_error("vins: solve_pending with no frame waiting");
  TrackedSlot w = std::move(*s.pending);
  s.pending.reset();
  w.report.pending = false;
  return s.finish_frame(w.t_ns, w.features, std::move(w.report));
}

WindowReport SlidingWindow::track_frame_impl(int64_t stamp_ns, const FrameFeatures& stamped, bool split) {
  Impl& s = *impl_;
  if (s.pending) solve_pending();
  WindowReport report;
  int64_t t_ns = stamp_ns + static_cast<int64_t>(std::llround(s.td_s * 1e9));
  if (s.count > 0 && t_ns <= s.slots[static_cast<size_t>(s.count - 1)].t_ns) {
    const int64_t previous = s.slots[static_cast<size_t>(s.count - 1)].t_ns;
    // An estimated t_d that fell by more than the frame gap would put the
    // slot before its predecessor: it stays just after it instead.
    if (!s.options.estimate_time_offset || stamp_ns <= previous - static_cast<int64_t>(std::llround(s.td_s * 1e9))) {
      throw std::invalid_argument("vins: frame times must increase");
    }
    t_ns = previous + 1000000;
  }
  // Each observation remembers the t_d its slot time was taken with.
  FrameFeatures features = stamped;
  const double slot_td_s = 1e-9 * static_cast<double>(t_ns - stamp_ns);
  for (auto& [id, point] : features) point.td_s = slot_td_s;
  if (s.warm && s.count == 0 && t_ns < s.warm->t_ns) return report;  // before the warm state: not used
  const int64_t t_pre0 = core::thread_cpu_ns();
  const int n = s.count;
  Slot& slot = s.slots[static_cast<size_t>(n)];
  slot.t_ns = t_ns;
  slot.imu.reset();
  if (n > 0) {
    const Slot& previous = s.slots[static_cast<size_t>(n - 1)];
    slot.imu = s.preintegrate(previous.t_ns, t_ns, previous.bias());
    common::NavState predicted = previous.nav_state();
    if (slot.imu && (s.initialized || s.warm)) {
      const common::ImuKinematics k =
          slot.imu->predict({predicted.q_w_i, predicted.p_w_i, predicted.v_w_i}, previous.bias(), s.g_w);
      predicted.q_w_i = k.q_w_i;
      predicted.p_w_i = k.p_w_i;
      predicted.v_w_i = k.v_w_i;
    }
    predicted.t_ns = t_ns;
    slot.set_nav_state(predicted);
  } else if (s.warm) {
    // The warm state carried to this frame (as is when the IMU does not reach it).
    common::NavState start = *s.warm;
    const optimization::ImuBias bias{start.b_g, start.b_a};
    if (t_ns > start.t_ns) {
      if (const auto imu = s.preintegrate(start.t_ns, t_ns, bias)) {
        const common::ImuKinematics k = imu->predict({start.q_w_i, start.p_w_i, start.v_w_i}, bias, s.g_w);
        start.q_w_i = k.q_w_i;
        start.p_w_i = k.p_w_i;
        start.v_w_i = k.v_w_i;
      }
    }
    start.t_ns = t_ns;
    slot.set_nav_state(start);
  } else {
    slot.set_nav_state(common::NavState{});
  }
  s.count = n + 1;
  // The frame's own stamp may lie before its slot (t_d > 0): the IMU from
  // there stays for predict_state.
  s.trim_imu(std::min(t_ns, stamp_ns));
  const int tracked = s.tracks.add_frame(n, features);
  report.keyframe = s.second_newest_is_keyframe(n, tracked);
  report.preintegration_ns = core::thread_cpu_ns() - t_pre0;
  if (split && s.initialized) {
    const int64_t p0 = core::thread_cpu_ns();
    TrackedSlot& w = s.pending.emplace();
    w.t_ns = t_ns;
    w.features = std::move(features);
    w.pose = s.front_end_pose();
    report.pose_ns = core::thread_cpu_ns() - p0;
    report.pending = true;
    report.initialized = true;
    report.window_states = s.count;
    w.report = report;
    return report;
  }
  return s.finish_frame(t_ns, features, report);
}

WindowReport SlidingWindow::Impl::finish_frame(int64_t t_ns, const FrameFeatures& features, WindowReport report) {
  Impl& s = *this;
  if (!s.initialized && s.warm) {
    if (s.count == s.capacity()) s.start_from_warm(report);
  } else if (!s.initialized) {
    if (s.count == s.capacity()) s.attempt_initialization(report);
  } else {
    s.optimize(report);
    const std::string why = s.failure();
    if (!why.empty()) {
      report.reset = true;
      report.reset_reason = why;
      s.reset_window(t_ns, features);
      report.initialized = false;
      report.window_states = s.count;
      return report;
    }
  }
  if (s.count == s.capacity()) s.slide(report.keyframe);
  report.initialized = s.initialized;
  report.window_states = s.count;
  return report;
}

void SlidingWindow::Impl::start_from_warm(WindowReport& report) {
  // The slots hold the IMU-propagated poses: they give the features their
  // depth (optimize triangulates first), and the solve refines the window.
  warm.reset();
  prior = Prior{};
  initialized = true;
  report.init_succeeded = true;
  optimize(report);
}

void SlidingWindow::Impl::attempt_initialization(WindowReport& report) {
  if (++frames_since_attempt < options.min_init_interval_frames) return;
  frames_since_attempt = 0;
  const int64_t t0 = core::thread_cpu_ns();
  report.init_attempted = true;
  std::vector<FrameFeatures> observed = tracks.frames(count);
  std::vector<InitFrame> frames(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    frames[static_cast<size_t>(k)].t_ns = slots[static_cast<size_t>(k)].t_ns;
    frames[static_cast<size_t>(k)].features = std::move(observed[static_cast<size_t>(k)]);
    frames[static_cast<size_t>(k)].imu_from_previous = k > 0 ? slots[static_cast<size_t>(k)].imu : nullptr;
    if (k > 0 && !frames[static_cast<size_t>(k)].imu_from_previous) {
      report.init_failure = "no IMU between frames";
      report.init_ns = core::thread_cpu_ns() - t0;
      return;
    }
  }
  std::string reason;
  const std::optional<InitResult> result = initialize(frames, T_i_c, options.init, reason);
  report.init_ns = core::thread_cpu_ns() - t0;
  if (!result) {
    report.init_failure = reason;
    return;
  }
  for (int k = 0; k < count; ++k) slots[static_cast<size_t>(k)].set_nav_state(result->states[static_cast<size_t>(k)]);
  tracks.set_depths_from_points(result->p_w_landmarks, backend::camera_poses(slots, count, T_i_c), options.min_depth,
                                options.max_depth);
  prior = Prior{};
  initialized = true;
  report.init_succeeded = true;
  optimize(report);
}

void SlidingWindow::Impl::optimize(WindowReport& report) {
  const int64_t t0 = core::thread_cpu_ns();
  for (int k = 1; k < count; ++k) {
    Slot& s = slots[static_cast<size_t>(k)];
    if (s.imu) {
      s.imu->repropagate_if_far(slots[static_cast<size_t>(k - 1)].bias(), options.repropagate_gyro,
                                options.repropagate_accel);
    }
  }
  tracks.triangulate(backend::camera_poses(slots, count, T_i_c), options.min_depth, options.max_depth, td_s);
  const int64_t t1 = core::thread_cpu_ns();

  backend::ProblemSettings settings;
  settings.sigma_px = options.sigma_px;
  settings.cauchy_scale = options.cauchy_scale;
  settings.g_w = g_w;
  settings.max_iterations = options.max_iterations;
  settings.max_solver_time_s = options.max_solver_time_s;
  settings.max_depth = options.max_depth;
  // Yaw and position are unobservable: with a prior nothing holds them, so
  // the solution is moved back to slot 0's yaw and position before the solve.
  const Eigen::Isometry3d T_w_i0_before = slots[0].T_w_i();
  settings.estimate_extrinsic = options.estimate_extrinsic;
  settings.estimate_time_offset = options.estimate_time_offset;
  settings.time_offset_prior_s = options.time_offset_s;
  settings.time_offset_std_s = options.time_offset_std_s;
  WindowProblem problem(settings, camera, T_i_c_block, td_s);
  problem.build(slots, count, tracks);
  const backend::SolveResult solved = problem.solve(slots, count, &prior);
  if (options.estimate_extrinsic) {
    const Eigen::Isometry3d T_i_c_solved = [&] {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = optimization::pose_rotation(T_i_c_block.data()).normalized().toRotationMatrix();
      T.translation() = optimization::pose_position(T_i_c_block.data());
      return T;
    }();
    T_i_c = T_i_c_solved;
  }
  if (prior.cost) {
    const Eigen::Isometry3d T_w_i0_after = slots[0].T_w_i();
    // The rotation about z closest to M = R_before R_after^T (which maps the
    // solved attitude back onto the old one). Not a difference of yaw
    // angles: those are ill-conditioned when the body x axis is near
    // vertical, as the EuRoC IMU's is.
    const Eigen::Matrix3d M = T_w_i0_before.linear() * T_w_i0_after.linear().transpose();
    const double dyaw = std::atan2(M(1, 0) - M(0, 1), M(0, 0) + M(1, 1));
    const Eigen::Matrix3d R_fix = Eigen::AngleAxisd(dyaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    for (int k = 0; k < count; ++k) {
      common::NavState st = slots[static_cast<size_t>(k)].nav_state();
      st.q_w_i = Eigen::Quaterniond(R_fix * st.q_w_i.toRotationMatrix()).normalized();
      st.p_w_i = R_fix * (st.p_w_i - T_w_i0_after.translation()) + T_w_i0_before.translation();
      st.v_w_i = R_fix * st.v_w_i;
      slots[static_cast<size_t>(k)].set_nav_state(st);
    }
  }
  report.iterations = solved.iterations;
  report.features_used = solved.features_used;
  report.triangulation_ns += (t1 - t0);
  report.solve_ns += core::thread_cpu_ns() - t1;

  // The marginalization needs this solve's factors: it is done here, at
  // the solved values, when the window is full.
  if (count == capacity()) {
    const int64_t t3 = core::thread_cpu_ns();
    if (report.keyframe) {
      prior = problem.marginalize_oldest(slots, &prior);
    } else {
      prior = problem.marginalize_second_newest(slots, count - 2, std::move(prior));
    }
    report.marginalization_ns += core::thread_cpu_ns() - t3;
  }
  // After the marginalization: the factors it linearizes point at the
  // inverse depths of the tracks, which removing a track frees.
  const int64_t t4 = core::thread_cpu_ns();
  remove_outliers();
  report.solve_ns += core::thread_cpu_ns() - t4;
}

void SlidingWindow::Impl::remove_outliers() {
  const std::vector<Eigen::Isometry3d> T_w_c = backend::camera_poses(slots, count, T_i_c);
  for (auto it = tracks.tracks().begin(); it != tracks.tracks().end();) {
    backend::Track& track = it->second;
    if (track.inverse_depth <= 0.0) {
      ++it;
      continue;
    }
    // The observations at the current t_d, as the solve saw them.
    const Eigen::Vector2d n0 = track.observations[0].n_at(td_s);
    const Eigen::Vector3d p_w =
        T_w_c[static_cast<size_t>(track.anchor)] * (Eigen::Vector3d(n0.x(), n0.y(), 1.0) / track.inverse_depth);
    bool bad = !std::isfinite(track.inverse_depth) || 1.0 / track.inverse_depth < options.min_depth;
    for (size_t k = 1; k < track.observations.size() && !bad; ++k) {
      const Eigen::Vector3d p_c = T_w_c[static_cast<size_t>(track.anchor) + k].inverse() * p_w;
      if (p_c.z() < options.min_depth) {
        bad = true;
        break;
      }
      bad = (camera->project(p_c) - track.observations[k].uv_at(td_s)).norm() > options.outlier_px;
    }
    if (bad) {
      it = tracks.tracks().erase(it);
    } else {
      ++it;
    }
  }
}

std::string SlidingWindow::Impl::failure() const {
  const Slot& newest = slots[static_cast<size_t>(count - 1)];
  const common::NavState st = newest.nav_state();
  if (!st.p_w_i.allFinite() || !st.v_w_i.allFinite() || !st.q_w_i.coeffs().allFinite() || !st.b_a.allFinite() ||
      !st.b_g.allFinite()) {
    return "non-finite state";
  }
  if (st.b_a.norm() > options.max_accel_bias) return "accelerometer bias " + std::to_string(st.b_a.norm());
  if (st.b_g.norm() > options.max_gyro_bias) return "gyro bias " + std::to_string(st.b_g.norm());
  if (count >= 2) {
    const common::NavState prev = slots[static_cast<size_t>(count - 2)].nav_state();
    const double jump = (st.p_w_i - prev.p_w_i).norm();
    if (jump > options.max_translation_jump) return "position jump " + std::to_string(jump) + " m";
    const double angle = core::log_quat(prev.q_w_i.conjugate() * st.q_w_i).norm() * 180.0 / M_PI;
    if (angle > options.max_rotation_jump_deg) return "rotation jump " + std::to_string(angle) + " deg";
  }
  return {};
}

void SlidingWindow::Impl::slide(bool keyframe) {
  const int old_count = count;
  if (keyframe) {
    const std::vector<Eigen::Isometry3d> T_w_c = backend::camera_poses(slots, 2, T_i_c);
    tracks.drop_oldest(T_w_c[0], T_w_c[1]);
    for (int k = 0; k + 1 < old_count; ++k) backend::move_slot(slots[static_cast<size_t>(k)], slots[static_cast<size_t>(k) + 1]);
    // The new slot 0 has no predecessor: its IMU link is gone with slot 0.
    slots[0].imu.reset();
    backend::shift_prior_blocks(prior, slots, 0, old_count);
  } else {
    const int newest = old_count - 1;
    Slot& kept = slots[static_cast<size_t>(newest - 1)];
    Slot& last = slots[static_cast<size_t>(newest)];
    // The dropped slot's IMU interval joins the newest one's.
    if (kept.imu && last.imu) {
      const std::vector<common::ImuMeasurement>& samples = last.imu->samples();
      for (size_t k = 1; k < samples.size(); ++k) kept.imu->add(samples[k]);
      last.imu = std::move(kept.imu);
    } else {
      last.imu.reset();
    }
    tracks.drop_second_newest(newest);
    backend::move_slot(kept, last);
    backend::shift_prior_blocks(prior, slots, newest - 1, old_count);
  }
  count = old_count - 1;
}

void SlidingWindow::Impl::reset_window(int64_t t_ns, const FrameFeatures& features) {
  ++resets;
  initialized = false;
  prior = Prior{};
  tracks.clear();
  count = 1;
  slots[0].t_ns = t_ns;
  slots[0].imu.reset();
  slots[0].set_nav_state(common::NavState{});
  tracks.add_frame(0, features);
  frames_since_attempt = 0;
  td_s = options.time_offset_s;  // as VINS-Mono's clearState
}

bool SlidingWindow::initialized() const { return impl_->initialized; }

void SlidingWindow::initialize_from(const common::NavState& state) { impl_->warm = state; }

bool SlidingWindow::warm_predicting() const { return impl_->warm.has_value() && impl_->count > 0; }

common::NavState SlidingWindow::Impl::front_end_pose() const {
  const Slot& newest = slots[static_cast<size_t>(count - 1)];
  const common::NavState predicted = newest.nav_state();
  if (count < 2 || !newest.imu) return predicted;
  const int n = count - 1;
  const std::vector<Eigen::Isometry3d> T_w_c = backend::camera_poses(slots, n, T_i_c);
  optimization::MotionOnlyMatches m;
  m.T_i_c = T_i_c;
  for (const auto& [id, track] : tracks.tracks()) {
    if (track.inverse_depth <= 0.0 || track.anchor >= n || track.last_slot() != n) continue;
    const Eigen::Vector2d& a = track.observations.front().n;
    m.p_w.push_back(T_w_c[static_cast<size_t>(track.anchor)] * (Eigen::Vector3d(a.x(), a.y(), 1.0) / track.inverse_depth));
    m.xy.push_back(track.observations.back().n);
  }
  optimization::MotionOnlyOptions o;
  o.sigma = options.sigma_px / camera->focal();
  o.huber = o.sigma;  // VINS-Mono's Cauchy loss scale 1 on the whitened residual
  o.min_depth = options.min_depth;
  const Eigen::Matrix<double, 6, 6> prior =
      optimization::motion_only_prior(*newest.imu, slots[static_cast<size_t>(n - 1)].nav_state().q_w_i.toRotationMatrix(), o);
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.linear() = predicted.q_w_i.toRotationMatrix();
  start.translation() = predicted.p_w_i;
  return optimization::motion_only_pose(predicted, prior, start, m, o).value_or(predicted);
}

common::NavState SlidingWindow::newest_state() const {
  if (impl_->pending) return impl_->pending->pose;
  if (impl_->count == 0) return {};
  return impl_->slots[static_cast<size_t>(impl_->count - 1)].nav_state();
}

common::NavState SlidingWindow::predict_state(int64_t t_ns) const {
  const Impl& s = *impl_;
  if (s.count == 0) return newest_state();
  return optimization::propagate_to(newest_state(), {s.imu.begin(), s.imu.end()}, t_ns, s.options.imu_noise, s.g_w);
}

Eigen::Matrix3d SlidingWindow::predict_camera_rotation(int64_t t0_ns, int64_t t1_ns) const {
  const Impl& s = *impl_;
  const std::vector<common::ImuMeasurement> samples(s.imu.begin(), s.imu.end());
  const Eigen::Vector3d b_g = s.count > 0 ? s.slots[static_cast<size_t>(s.count - 1)].bias().gyro : Eigen::Vector3d::Zero();
  const Eigen::Matrix3d R_i0_i1 = common::integrate_gyro(samples, t0_ns, t1_ns, b_g).toRotationMatrix();
  return s.T_i_c.linear().transpose() * R_i0_i1 * s.T_i_c.linear();
}

double SlidingWindow::time_offset_s() const { return impl_->td_s; }

void SlidingWindow::set_newest_velocities(
    const std::map<uint64_t, std::pair<Eigen::Vector2d, Eigen::Vector2d>>& velocities) {
  if (impl_->count > 0) impl_->tracks.set_velocities(impl_->count - 1, velocities);
}
Eigen::Isometry3d SlidingWindow::T_i_c() const { return impl_->T_i_c; }
void SlidingWindow::set_max_iterations(int n) { impl_->options.max_iterations = n < 1 ? 1 : n; }
int SlidingWindow::resets() const { return impl_->resets; }
const WindowOptions& SlidingWindow::options() const { return impl_->options; }

}  // namespace crvios::vins
