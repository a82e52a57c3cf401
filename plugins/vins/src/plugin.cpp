// The vins estimator plugin: the shared front-end in mono mode (cam0 only,
// VINS-Mono's feature budget and minimum separation) feeding the sliding
// window (backend/sliding_window.hpp), behind the crvios C ABI through the
// shared estimator glue.
#include <crvios/common/frontend/tracker_stages.hpp>
#include <crvios/calibration_estimate.h>
#include <crvios/common/plugin/estimator_plugin.hpp>
#include <crvios/core/time/cpu_clock.hpp>
#include <crvios/params.h>
#include <crvios/vins/backend/sliding_window.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <utility>

namespace {

using crvios::common::plugin::Cameras;
using crvios::common::plugin::FrameImages;
using crvios::common::plugin::StateEstimate;
using crvios::vins::SlidingWindow;

/// vins's stages of crvios.stage_times/1: the front-end's, then the
/// back-end's parts of a frame (WindowReport).
class VinsStages {
 public:
  explicit VinsStages(crvios::sdk::StageTable& table)
      : frontend_(table),
        first_(table.declare({"backend.preintegration",
                              "IMU preintegration to the frame, state prediction (split: and its motion-only pose)"})) {
    table.declare({"backend.triangulation", "repropagation at moved biases, triangulation of new tracks"});
    table.declare({"backend.solve", "the window's optimization and outlier removal"});
    table.declare({"backend.marginalization", "the prior after a slot leaves the window"});
    table.declare({"backend.initialization", "structure from motion and visual-inertial alignment attempts"});
  }
  void add(const crvios::common::TrackerStats& tracker, const crvios::vins::WindowReport& r,
           crvios::sdk::StageTable& table) const {
    frontend_.add(tracker, table);
    add_window(r, table);
  }
  void add_window(const crvios::vins::WindowReport& r, crvios::sdk::StageTable& table) const {
    table.add(first_, r.preintegration_ns + r.pose_ns);
    table.add(first_ + 1, r.triangulation_ns);
    table.add(first_ + 2, r.solve_ns);
    table.add(first_ + 3, r.marginalization_ns);
    table.add(first_ + 4, r.init_ns);
  }

 private:
  crvios::common::TrackerStages frontend_;
  size_t first_;
};

class VinsPlugin : public crvios::common::plugin::EstimatorPlugin {
 public:
  explicit VinsPlugin(const crvios_estimator_config& config)
      : EstimatorPlugin(config, {"vins", Cameras::Mono, {}}) {
    // VINS-Mono's front-end: at most 150 features (online, the paper's Phi).
    frontend_ = declare_frontend({{20, 500, 150, true},
                                  {1, 16, 4, false},
                                  {1, 16, 5, false},
                                  {0.25, 1.0, 1.0, false},
                                  {5, 80, 15, false}});
    p_window_ = declare_canonical(CRVIOS_PARAM_BACKEND_WINDOW_SIZE, {4, 30, 10, false, "keyframes in the window (W)"});
    // Online for the deadline policy, which lowers it under load; the vins
    // CRVIOS profiles leave it alone (delta_thresholds' gain_iterations 0).
    p_max_iterations_ = declare_canonical(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS,
                                          {1, 50, 8, true, "solver iterations per solve (Lambda)"});
    p_min_distance_ = declare_param({"vins.min_feature_distance_px", "least distance between features", "px", 5, 80, 30,
                                     true, false});
    p_sigma_ = declare_param({"vins.feature_noise_px", "reprojection noise std", "px", 0.3, 10.0, 1.5, false, false});
    p_parallax_ = declare_param({"vins.keyframe_parallax_px", "average parallax that makes a keyframe",
                                 "px", 1.0, 100.0, 10.0, false, false});
    // 100 ms, not VINS-Mono's 40: as a wall-time cap, 40 ms cut solves short on a
    // loaded machine often enough that two runs of one profile on one render
    // differed by up to 2.7x in ATE (plugins/vins/README.md). The cap now counts
    // the solving thread's CPU time (optimization/solver_options.hpp), which a
    // neighbour on the other core still inflates by up to ~40 %; the solve
    // takes 13 ms median, 19 ms p95 here, so 100 ms guards against a stuck solve.
    p_solver_time_ = declare_param({"vins.solver_time_ms", "time cap of one solve (thread CPU time)", "ms", 5.0,
                                    1000.0, 100.0, false, false});
    // The white-noise densities the window assumes, as factors on the
    // calibration's (datasheet) densities. What matters to a preintegrated
    // interval of 0.05-0.5 s is the noise below a few hertz: the rotor
    // vibration at 10-100 Hz integrates to almost nothing. On the real
    // V1_01 IMU in flight, the residual against its ground truth has 1.05e-6
    // (rad/s)^2 per gyro axis and 8.2e-4 (m/s^2)^2 per accelerometer axis in
    // 0-5 Hz (crvios sim-compare), i.e. densities of 2.7 and 6.4 times the
    // datasheet's 1.7e-4 rad/s/sqrt(Hz) and 2.0e-3 m/s^2/sqrt(Hz); the
    // defaults are those, rounded. (VINS-Mono's EuRoC file uses 24 and 40
    // times, hand-set; at 20 both, vins was 30-50 % less accurate on the
    // realistic V1_02 renders: plugins/vins/README.md.)
    p_gyro_noise_scale_ = declare_param({"vins.gyro_noise_scale", "factor on the calibrated gyro white-noise density",
                                         "", 0.5, 100.0, 3.0, false, false});
    p_accel_noise_scale_ = declare_param({"vins.accel_noise_scale",
                                          "factor on the calibrated accelerometer white-noise density", "", 0.5, 100.0,
                                          6.0, false, false});
    p_estimate_extrinsic_ = declare_param({"vins.estimate_extrinsic", "refine the camera-IMU extrinsic online (1) or hold it (0)",
                                           "", 0, 1, 1, true, false});
    // msckf's ids and meaning: t_imu = t_cam + t_d, the prior around the
    // calibration's time_offset_ns. Held by default: online t_d costs a
    // little where the rig is synchronized (plugins/vins/README.md).
    p_calib_time_offset_ = declare_param({"calibration.time_offset",
                                          "estimate the camera-IMU time offset t_d online (1) or hold it (0)", "", 0, 1,
                                          0, true, false});
    p_calib_time_offset_std_ = declare_param(
        {"calibration.time_offset_std_ms", "prior std of t_d", "ms", 0.1, 100.0, 20.0, false, false});
    p_imu_walk_scale_ = declare_param({"vins.imu_walk_scale", "factor on the calibrated bias random walks", "", 0.1,
                                       100.0, 1.0, false, false});
    // VINS-Mono's `freq` (10 Hz in its EuRoC file, on the 20 Hz cameras):
    // the front-end tracks every frame, so that KLT sees small motions; the
    // window solves every n-th of the frames it is given. On the realistic
    // V1_02 renders, seeds 1-5, every second frame is more accurate than
    // every frame (posyaw median 0.040 against 0.054 m) at half the solves
    // (plugins/vins/README.md). A count, not a rate, so that it composes
    // with the frames a policy drops: a time-based gate would solve the
    // same frames with or without the agility dropper.
    // Online: the deadline policy raises it under load (policies/deadline/README.md).
    p_solve_every_ = declare_canonical(CRVIOS_PARAM_BACKEND_SOLVE_INTERVAL,
                                       {1, 10, 2, true, "the window solves every n-th frame it is given"});
  }

  int32_t on_start() override {
    crvios::common::TrackerParams base;
    base.min_feature_distance = static_cast<int>(param(p_min_distance_));
    const int32_t status = make_tracker(tracker_params(frontend_, base), tracker_);
    if (status != CRVIOS_OK) return status;

    const crvios_imu_calibration& imu = calibration().imu;
    crvios::vins::WindowOptions opt;
    opt.window_size = static_cast<int>(param(p_window_));
    opt.max_iterations = static_cast<int>(param(p_max_iterations_));
    opt.max_solver_time_s = param(p_solver_time_) * 1e-3;
    const double focal = rig().cam0.focal();
    opt.keyframe_parallax = param(p_parallax_) / focal;
    opt.sigma_px = param(p_sigma_);
    opt.outlier_px = 6.0 * opt.sigma_px;  // a 6-sigma residual is not noise
    opt.gravity = imu.gravity_magnitude;
    const double walk = param(p_imu_walk_scale_);
    opt.imu_noise.gyro_noise_density = param(p_gyro_noise_scale_) * imu.gyro_noise_density;
    opt.imu_noise.accel_noise_density = param(p_accel_noise_scale_) * imu.accel_noise_density;
    opt.imu_noise.gyro_random_walk = walk * imu.gyro_random_walk;
    opt.imu_noise.accel_random_walk = walk * imu.accel_random_walk;
    opt.estimate_extrinsic = param(p_estimate_extrinsic_) > 0.5;
    opt.time_offset_s = 1e-9 * static_cast<double>(calibration().cameras[0].time_offset_ns);
    opt.estimate_time_offset = param(p_calib_time_offset_) > 0.5;
    estimate_time_offset_ = opt.estimate_time_offset;
    opt.time_offset_std_s = param(p_calib_time_offset_std_) * 1e-3;
    solve_every_ = static_cast<int>(param(p_solve_every_));
    opt.init.gravity = imu.gravity_magnitude;
    // VINS-Mono's thresholds are in pixels at its virtual focal length 460;
    // here they are in pixels of this camera.
    opt.init.min_parallax = 30.0 / focal;
    opt.init.essential_threshold = 0.3 / focal;
    try {
      window_ = std::make_unique<SlidingWindow>(opt, std::make_shared<crvios::core::CameraModel>(rig().cam0),
                                                rig().T_i_c0);
    } catch (const std::invalid_argument& e) {
      return fail(e.what(), CRVIOS_ERR_BAD_CONFIG);
    }
    return CRVIOS_OK;
  }

  void on_param_changed(size_t index) override {
    if (!window_) return;  // before start: read in on_start
    if (index == p_solve_every_) {
      solve_every_ = static_cast<int>(param(index));
      return;
    }
    if (index == p_max_iterations_) {
      window_->set_max_iterations(static_cast<int>(param(index)));
      return;
    }
    apply_frontend_change(frontend_, index, param(index), *tracker_);
  }

  int32_t on_imu(const crvios_imu_sample& s) override {
    window_->add_imu(crvios::common::plugin::imu_from_abi(s));
    newest_imu_ns_ = std::max(newest_imu_ns_, s.t_ns);
    return CRVIOS_OK;
  }

  /// One frame into the window, with the log lines of what it did.
  crvios::vins::WindowReport run_window(int64_t stamp_ns, const crvios::vins::FrameFeatures& features) {
    const crvios::vins::WindowReport report = window_->process_frame(stamp_ns, features);
    if (report.reset) {
      std::fprintf(stderr, "vins: t=%lld: reset (%s)\n", static_cast<long long>(stamp_ns), report.reset_reason.c_str());
    }
    if (report.init_succeeded) std::fprintf(stderr, "vins: t=%lld: initialized\n", static_cast<long long>(stamp_ns));
    return report;
  }

  int32_t process(const FrameImages& images, crvios_frame_stats& stats) override {
    const int64_t fe0 = crvios::core::thread_cpu_ns();
    const Eigen::Matrix3d R_pred = prev_frame_ns_ >= 0 ? window_->predict_camera_rotation(prev_frame_ns_, images.t_ns)
                                                       : Eigen::Matrix3d::Identity();
    const std::vector<crvios::common::FeatureObservation>& obs =
        tracker_->process(images.t_ns, images.cam0, images.cam1, R_pred);
    // Image-plane velocities against the previous frame, as VINS-Mono's
    // tracker: the time-offset factor moves each observation along them.
    std::swap(older_features_, previous_features_);
    std::swap(previous_features_, features_);
    features_.clear();
    const double dt_s = prev_frame_ns_ >= 0 ? 1e-9 * static_cast<double>(images.t_ns - prev_frame_ns_) : 0.0;
    for (const auto& o : obs) {
      crvios::vins::FeaturePoint point{o.n0, o.uv0};
      const auto before = previous_features_.find(o.id);
      if (dt_s > 0.0 && before != previous_features_.end()) {
        point.n_velocity = (o.n0 - before->second.n) / dt_s;
        point.uv_velocity = (o.uv0 - before->second.uv) / dt_s;
      }
      features_.emplace(o.id, point);
    }
    // The previous frame (in the window, or waiting for the IMU) now has a
    // frame on either side: central differences, centred on it and with
    // half the noise of the one-sided ones (noise in the velocity biases
    // t_d towards zero, as any noisy regressor does).
    std::map<uint64_t, std::pair<Eigen::Vector2d, Eigen::Vector2d>> central;
    if (estimate_time_offset_ && (previous_given_ || pending_) && older_frame_ns_ >= 0) {
      const double span_s = 1e-9 * static_cast<double>(images.t_ns - older_frame_ns_);
      for (const auto& [id, now] : features_) {
        const auto older = older_features_.find(id);
        if (older == older_features_.end() || previous_features_.count(id) == 0) continue;
        central.emplace(id, std::make_pair((now.n - older->second.n) / span_s, (now.uv - older->second.uv) / span_s));
      }
      if (previous_given_) window_->set_newest_velocities(central);
    }
    older_frame_ns_ = prev_frame_ns_;
    const int64_t fe1 = crvios::core::thread_cpu_ns();
    prev_frame_ns_ = images.t_ns;
    last_t_ns_ = images.t_ns;
    bool ran = false;
    crvios::vins::WindowReport report;
    if (pending_) {
      for (const auto& [id, v] : central) {
        const auto it = pending_->features.find(id);
        if (it == pending_->features.end()) continue;
        it->second.n_velocity = v.first;
        it->second.uv_velocity = v.second;
      }
      report = run_window(pending_->stamp_ns, pending_->features);
      ran = true;
      pending_.reset();
    }
    // Frames since the last solve; the first frame is solved.
    const bool solve = frames_since_solve_ < 0 || frames_since_solve_ + 1 >= solve_every_;
    frames_since_solve_ = solve ? 0 : frames_since_solve_ + 1;
    previous_given_ = false;
    if (solve) {
      // With t_d > 0 the frame's slot (stamp + t_d) lies past the IMU the
      // host has given: as VINS-Mono, the frame waits for the IMU to reach
      // it (the next frame's), instead of extrapolating the last sample,
      // which biased t_d by +2 ms at 20 ms. Its estimate meanwhile is the
      // IMU-propagated one, as on a frame between solves.
      const int64_t td_ns = static_cast<int64_t>(std::llround(window_->time_offset_s() * 1e9));
      if (td_ns > 0 && newest_imu_ns_ < images.t_ns + td_ns) {
        pending_ = PendingFrame{images.t_ns, features_};
      } else if (split() && window_->initialized()) {
        // crvios.pose_first/1: the pose from the tracks now, the solve in solve().
        report = window_->track_frame(images.t_ns, features_);
        previous_given_ = true;
        if (report.pending) {
          lost_this_frame_ = false;
          crvios::common::plugin::add_tracker_stats(tracker_->stats(), false, stats);
          stage_index_.add(tracker_->stats(), report, stages());
          stats.window_states = report.window_states;
          stats.iterations = -1;
          stats.frontend_ns = fe1 - fe0;
          stats.backend_ns = crvios::core::thread_cpu_ns() - fe1;
          defer_backend();
          return CRVIOS_OK;
        }
        ran = true;
      } else {
        report = run_window(images.t_ns, features_);
        ran = true;
        previous_given_ = true;
      }
    }
    if (!ran) {
      // Not solved: the estimate is the window's newest state propagated to
      // this frame (estimate()); the stats say no solve ran.
      lost_this_frame_ = false;
      crvios::common::plugin::add_tracker_stats(tracker_->stats(), false, stats);
      stage_index_.add(tracker_->stats(), crvios::vins::WindowReport{}, stages());
      stats.window_states = window_states_;
      stats.iterations = -1;
      stats.frontend_ns = fe1 - fe0;
      stats.backend_ns = 0;
      return CRVIOS_OK;
    }
    const int64_t be1 = crvios::core::thread_cpu_ns();
    lost_this_frame_ = report.reset;

    crvios::common::plugin::add_tracker_stats(tracker_->stats(), false, stats);
    stage_index_.add(tracker_->stats(), report, stages());
    stats.features_used = report.features_used;
    stats.window_states = report.window_states;
    window_states_ = report.window_states;
    stats.iterations = report.iterations;
    stats.frontend_ns = fe1 - fe0;
    stats.backend_ns = be1 - fe1;
    return CRVIOS_OK;
  }

  bool has_pose_first() const override { return true; }

  int32_t solve(crvios_frame_stats& stats) override {
    const int64_t t0 = crvios::core::thread_cpu_ns();
    crvios::vins::WindowReport report = window_->solve_pending();
    if (report.reset)
      std::fprintf(stderr, "vins: t=%lld: reset (%s)\n", static_cast<long long>(last_t_ns_), report.reset_reason.c_str());
    lost_this_frame_ = report.reset;
    crvios::vins::WindowReport back = report;
    back.preintegration_ns = back.pose_ns = 0;  // counted when the front-end ran
    stage_index_.add_window(back, stages());
    stats.features_used = report.features_used;
    stats.window_states = report.window_states;
    window_states_ = report.window_states;
    stats.iterations = report.iterations;
    stats.backend_ns += crvios::core::thread_cpu_ns() - t0;
    return CRVIOS_OK;
  }

  uint32_t tracking_status() const override {
    // A reset leaves no state, and the ABI pairs "no state" with
    // INITIALIZING: the reset shows in frames.csv as ok -> initializing (and
    // in the log); lost_this_frame_ only keeps the record of it.
    if (window_ && window_->warm_predicting()) return CRVIOS_TRACKING_DEGRADED;  // IMU only, depth to come
    return window_ && window_->initialized() ? CRVIOS_TRACKING_OK : CRVIOS_TRACKING_INITIALIZING;
  }

  bool has_warm_start() const override { return true; }
  int32_t warm_start(const crvios::common::plugin::WarmStart& start) override {
    // Position and yaw are the gauge (the solve keeps the oldest slot's);
    // the window has no prior to take the host's covariance.
    window_->initialize_from(start.state);
    return CRVIOS_OK;
  }

  uint32_t calibration_estimated() const override {
    return (param(p_estimate_extrinsic_) > 0.5 ? CRVIOS_CALIBRATION_EXTRINSICS : 0u) |
           (param(p_calib_time_offset_) > 0.5 ? CRVIOS_CALIBRATION_TIME_OFFSET : 0u);
  }

  std::optional<CalibrationEstimate> calibration_estimate() const override {
    if (!window_ || !window_->initialized()) return std::nullopt;
    CalibrationEstimate c;
    c.time_offset_s = window_->time_offset_s();
    c.T_i_c[0] = window_->T_i_c();
    c.T_i_c[1] = rig().T_i_c1;
    return c;
  }

  std::optional<StateEstimate> estimate() const override {
    if (!window_ || !(window_->initialized() || window_->warm_predicting()) || last_t_ns_ < 0) return std::nullopt;
    // The state at the frame's stamp on the IMU clock: its slot is at stamp
    // + t_d, so a solved frame's state is propagated by -t_d (nothing when
    // t_d is 0: predict_state then returns the newest slot's state).
    StateEstimate e{window_->predict_state(last_t_ns_), std::nullopt, std::nullopt};
    e.state.t_ns = last_t_ns_;
    return e;
  }

 private:
  crvios::common::plugin::FrontendParams frontend_{};
  std::unique_ptr<crvios::common::StereoTracker> tracker_;
  std::unique_ptr<SlidingWindow> window_;
  crvios::vins::FrameFeatures features_, previous_features_, older_features_;
  int64_t older_frame_ns_ = -1;
  int64_t newest_imu_ns_ = std::numeric_limits<int64_t>::min();
  /// A frame waiting for the IMU to reach stamp + t_d.
  struct PendingFrame {
    int64_t stamp_ns;
    crvios::vins::FrameFeatures features;
  };
  std::optional<PendingFrame> pending_;
  bool previous_given_ = false;  ///< the previous frame went to the window
  bool estimate_time_offset_ = false;
  int64_t prev_frame_ns_ = -1, last_t_ns_ = -1;
  bool lost_this_frame_ = false;
  int32_t window_states_ = 0;
  int solve_every_ = 1;
  int frames_since_solve_ = -1;
  size_t p_window_, p_max_iterations_, p_min_distance_, p_sigma_, p_parallax_, p_solver_time_, p_gyro_noise_scale_, p_accel_noise_scale_,
      p_imu_walk_scale_, p_estimate_extrinsic_, p_solve_every_, p_calib_time_offset_, p_calib_time_offset_std_;
  VinsStages stage_index_{stages()};
};

}  // namespace

CRVIOS_LIBRARY(crvios::sdk::estimator_entry<VinsPlugin>(
    {"vins", "Monocular sliding-window VIO", "0.1.0", "crvios",
     "Monocular sliding-window visual-inertial optimization after VINS-Mono (Qin, Li, Shen 2018): FAST+KLT mono "
     "front-end with gyro-aided two-point RANSAC, SfM and visual-inertial alignment from an unknown state, Ceres "
     "window of W keyframes with IMU preintegration factors and inverse-depth reprojection factors, two-way "
     "marginalization into a Schur-complement prior, failure detection and reset."}))
