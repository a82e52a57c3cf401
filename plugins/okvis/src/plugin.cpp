// The okvis estimator plugin: the OKVIS-style estimator (estimator.hpp) on
// the rig's two cameras, behind the crvios C ABI through the shared
// estimator glue.
#include <crvios/common/plugin/estimator_plugin.hpp>
#include <crvios/core/time/cpu_clock.hpp>
#include <crvios/okvis/estimator.hpp>
#include <crvios/params.h>

#include <cstdio>
#include <memory>

namespace {

using crvios::common::plugin::Cameras;
using crvios::common::plugin::FrameImages;
using crvios::common::plugin::StateEstimate;
using crvios::okvis::FrameReport;

/// okvis's stages of crvios.stage_times/1.
class OkvisStages {
 public:
  explicit OkvisStages(crvios::sdk::StageTable& table)
      : first_(table.declare({"frontend.detection", "Harris corners with grid uniformity, BRISK descriptors"})) {
    table.declare({"frontend.matching", "landmarks matched by projection, stereo matching of new keypoints"});
    table.declare({"frontend.ransac", "3D-2D RANSAC of the landmark matches"});
    table.declare({"backend.solve", "the window's optimization and outlier removal"});
    table.declare({"backend.marginalization", "frames and keyframes leaving the window into the prior"});
  }
  void add(const FrameReport& r, crvios::sdk::StageTable& table) const {
    table.add(first_, r.detection_ns);
    table.add(first_ + 1, r.matching_ns);
    table.add(first_ + 2, r.ransac_ns);
    table.add(first_ + 3, r.solve_ns);
    table.add(first_ + 4, r.marginalization_ns);
  }

 private:
  size_t first_;
};

class OkvisPlugin : public crvios::common::plugin::EstimatorPlugin {
 public:
  explicit OkvisPlugin(const crvios_estimator_config& config)
      : EstimatorPlugin(config, {"okvis", Cameras::Stereo, {}}) {
    // The paper fixes OKVIS's parameters before the run (its delta_thresholds
    // leaves them alone: the CRVIOS profiles do not name them); Phi and Lambda
    // are online for the deadline policy, which lowers them under load.
    p_max_features_ = declare_canonical(CRVIOS_PARAM_FRONTEND_MAX_FEATURES,
                                        {20, 1000, 200, true, "most keypoints per image (Phi)"});
    p_keyframes_ = declare_canonical(CRVIOS_PARAM_BACKEND_KEYFRAME_WINDOW, {1, 20, 5, false});
    p_imu_frames_ = declare_canonical(CRVIOS_PARAM_BACKEND_IMU_WINDOW, {2, 10, 3, false});
    p_max_iterations_ = declare_canonical(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS,
                                          {1, 50, 4, true, "solver iterations per frame (Lambda)"});
    p_harris_ = declare_param({"okvis.harris_threshold", "Harris response a corner must exceed", "", 1e-8, 1e-2,
                               1e-5, false, false});
    p_hamming_ = declare_param({"okvis.max_hamming", "largest Hamming distance of a descriptor match", "bits", 10,
                                200, 60, true, false});
    p_sigma_ = declare_param({"okvis.keypoint_noise_px", "reprojection noise std at the reference keypoint size",
                              "px", 0.2, 10.0, 1.0, false, false});
    p_solver_time_ = declare_param({"okvis.solver_time_ms", "time cap of one solve (thread CPU time)", "ms", 2.0,
                                    1000.0, 100.0, false, false});
    p_imu_noise_scale_ = declare_param({"okvis.imu_noise_scale", "factor on the calibrated IMU noise densities",
                                        "", 0.5, 100.0, 4.0, false, false});
    p_area_ = declare_param({"okvis.keyframe_area_ratio", "matched-keypoint hull share below which a keyframe is made",
                             "", 0.0, 1.0, 0.5, false, false});
    p_ratio_ = declare_param({"okvis.keyframe_match_ratio", "matched-keypoint share below which a keyframe is made",
                              "", 0.0, 1.0, 0.3, false, false});
    p_subpixel_ = declare_param({"okvis.subpixel",
                                 "1: keypoints at the peak of a quadric fitted to their 3x3 Harris responses (BRISK's "
                                 "refinement); 0: at integer pixels",
                                 "", 0, 1, 1, true, false});
    p_calib_ = declare_param({"okvis.estimate_extrinsics",
                              "both cameras' extrinsics T_i_c estimated online under a prior around the calibration "
                              "(OKVIS's online calibration): 1 in the solves of new keyframes, 2 in every solve; 0: "
                              "held constant",
                              "", 0, 2, 2, true, false});
    p_stereo_every_ = declare_param({"okvis.stereo_every_frame",
                                     "1: detect and match in cam1 in every frame (OKVIS); 0: only in the frames that "
                                     "become keyframes, where the stereo pairs make new landmarks",
                                     "", 0, 1, 1, true, false});
    p_calib_rot_ = declare_param({"okvis.extrinsic_prior_deg", "prior std of each extrinsic's rotation, per axis",
                                  "deg", 0.01, 10.0, 0.5, false, false});
    p_calib_trans_ = declare_param({"okvis.extrinsic_prior_mm", "prior std of each extrinsic's translation, per axis",
                                    "mm", 0.1, 100.0, 5.0, false, false});
  }

  int32_t on_start() override {
    crvios::okvis::EstimatorOptions o;
    o.detector.max_features = static_cast<int>(param(p_max_features_));
    o.detector.harris_threshold = param(p_harris_);
    o.detector.subpixel = param(p_subpixel_) != 0.0;
    o.estimate_extrinsics = param(p_calib_) != 0.0;
    o.extrinsics_every_frame = param(p_calib_) == 2.0;
    o.stereo_every_frame = param(p_stereo_every_) != 0.0;
    o.extrinsic_sigma_rot_rad = param(p_calib_rot_) * 3.14159265358979323846 / 180.0;
    o.extrinsic_sigma_trans_m = param(p_calib_trans_) * 1e-3;
    o.stereo.max_hamming = static_cast<int>(param(p_hamming_));
    o.projection.max_hamming = o.stereo.max_hamming;
    o.keyframe_window = static_cast<int>(param(p_keyframes_));
    o.imu_window = static_cast<int>(param(p_imu_frames_));
    o.max_iterations = static_cast<int>(param(p_max_iterations_));
    o.max_solver_time_s = param(p_solver_time_) * 1e-3;
    o.sigma_px = param(p_sigma_);
    o.keyframe_area_ratio = param(p_area_);
    o.keyframe_match_ratio = param(p_ratio_);
    const crvios_imu_calibration& imu = calibration().imu;
    const double scale = param(p_imu_noise_scale_);
    o.imu_noise.gyro_noise_density = scale * imu.gyro_noise_density;
    o.imu_noise.accel_noise_density = scale * imu.accel_noise_density;
    o.imu_noise.gyro_random_walk = scale * imu.gyro_random_walk;
    o.imu_noise.accel_random_walk = scale * imu.accel_random_walk;
    o.gravity = imu.gravity_magnitude;
    o.init.gravity = imu.gravity_magnitude;
    // Held at the calibration's (t_imu = t_cam + t_d); not estimated.
    o.time_offset_ns = calibration().cameras[0].time_offset_ns;
    try {
      estimator_ = std::make_unique<crvios::okvis::Estimator>(o, rig().cam0, *rig().cam1, rig().T_i_c0, rig().T_i_c1);
      estimator_->set_split(split());
    } catch (const std::invalid_argument& e) {
      return fail(e.what(), CRVIOS_ERR_BAD_CONFIG);
    }
    return CRVIOS_OK;
  }

  void on_param_changed(size_t index) override {
    if (!estimator_) return;
    if (index == p_max_features_) estimator_->set_max_features(static_cast<int>(param(index)));
    if (index == p_max_iterations_) estimator_->set_max_iterations(static_cast<int>(param(index)));
  }

  int32_t on_imu(const crvios_imu_sample& s) override {
    estimator_->add_imu(crvios::common::plugin::imu_from_abi(s));
    return CRVIOS_OK;
  }

  bool has_pose_first() const override { return true; }

  int32_t process(const FrameImages& images, crvios_frame_stats& stats) override {
    const int64_t t0 = crvios::core::thread_cpu_ns();
    const FrameReport r = split() ? estimator_->track(images.t_ns, images.cam0, images.cam1)
                                  : estimator_->process_frame(images.t_ns, images.cam0, images.cam1);
    const int64_t t1 = crvios::core::thread_cpu_ns();
    last_t_ns_ = images.t_ns;
    if (r.pending) {
      reset_ = false;
      stages_.add(r, stages());
      report_stats(r, t1 - t0, stats);
      defer_backend();
      return CRVIOS_OK;
    }
    finish(r, t1 - t0, stats);
    return CRVIOS_OK;
  }

  int32_t solve(crvios_frame_stats& stats) override {
    const int64_t t0 = crvios::core::thread_cpu_ns();
    const FrameReport r = estimator_->solve_pending();
    // process() left the front-end's CPU in the stats: the frame's so far.
    const int64_t cpu = crvios::core::thread_cpu_ns() - t0 + stats.frontend_ns + stats.backend_ns;
    // The front-end's stage times were added when it ran.
    FrameReport back = r;
    back.detection_ns = back.matching_ns = back.ransac_ns = 0;
    stages_.add(back, stages());
    finish_stats(r, cpu, stats);
    return CRVIOS_OK;
  }

  void finish(const FrameReport& r, int64_t cpu_ns, crvios_frame_stats& stats) {
    stages_.add(r, stages());
    finish_stats(r, cpu_ns, stats);
  }

  void finish_stats(const FrameReport& r, int64_t cpu_ns, crvios_frame_stats& stats) {
    reset_ = r.reset;
    if (r.reset) {
      std::fprintf(stderr, "okvis: t=%lld: reset (%s)\n", static_cast<long long>(last_t_ns_), r.reset_reason.c_str());
    }
    report_stats(r, cpu_ns, stats);
  }

  /// `cpu_ns`: the frame's thread CPU so far (front-end, and the solve once run).
  static void report_stats(const FrameReport& r, int64_t cpu_ns, crvios_frame_stats& stats) {
    stats.features_detected = r.detected;
    stats.features_tracked = r.matched;
    stats.features_stereo_matched = r.stereo_matched;
    stats.features_used = r.landmarks_used;
    stats.window_states = r.window_states;
    stats.iterations = r.pending ? -1 : r.iterations;
    stats.frontend_ns = r.detection_ns + r.matching_ns + r.ransac_ns;
    stats.backend_ns = cpu_ns - stats.frontend_ns;
  }

  uint32_t tracking_status() const override {
    if (!estimator_ || !estimator_->initialized()) return CRVIOS_TRACKING_INITIALIZING;
    // The frame of a reset restarts the window from the IMU-propagated
    // state: degraded, so that frames.csv shows it.
    return reset_ ? CRVIOS_TRACKING_DEGRADED : CRVIOS_TRACKING_OK;
  }

  bool has_warm_start() const override { return true; }
  int32_t warm_start(const crvios::common::plugin::WarmStart& start) override {
    // The host's covariance, when it has one, sets the prior's sigmas; else the static start's.
    estimator_->initialize_from(start.state, crvios::common::plugin::start_sigmas(start));
    return CRVIOS_OK;
  }

  std::optional<StateEstimate> estimate() const override {
    if (!estimator_ || !estimator_->initialized() || last_t_ns_ < 0) return std::nullopt;
    // The state at the frame's stamp: its window frame is at stamp + t_d.
    StateEstimate e{calibration().cameras[0].time_offset_ns != 0 ? estimator_->state_at(last_t_ns_)
                                                                  : estimator_->newest_state(),
                    std::nullopt, std::nullopt};
    e.state.t_ns = last_t_ns_;
    return e;
  }

 private:
  std::unique_ptr<crvios::okvis::Estimator> estimator_;
  int64_t last_t_ns_ = -1;
  bool reset_ = false;
  size_t p_max_features_, p_keyframes_, p_imu_frames_, p_max_iterations_, p_stereo_every_, p_harris_, p_hamming_, p_sigma_,
      p_solver_time_, p_imu_noise_scale_, p_area_, p_ratio_, p_subpixel_, p_calib_,
      p_calib_rot_, p_calib_trans_;
  OkvisStages stages_{stages()};
};

}  // namespace

CRVIOS_LIBRARY(crvios::sdk::estimator_entry<OkvisPlugin>(
    {"okvis", "Stereo keyframe-based VIO", "0.1.0", "crvios",
     "Stereo keyframe-based visual-inertial optimization after OKVIS (Leutenegger et al. 2015): Harris corners with "
     "grid uniformity and BRISK descriptors, stereo matching on the epipolar line, landmarks matched by IMU-predicted "
     "projection and Hamming distance, 3D-2D RANSAC; Ceres window of keyframes and recent IMU-linked frames over "
     "poses, speed-and-bias and 3D landmarks, keyframe-overlap selection, partial marginalization into a prior."}))
