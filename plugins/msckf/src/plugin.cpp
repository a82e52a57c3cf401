// The msckf estimator plugin: the shared stereo front-end feeding the MSCKF
// core, behind the crvios C ABI (through the shared estimator glue).
#include <crvios/core/time/cpu_clock.hpp>
#include <crvios/common/plugin/estimator_plugin.hpp>
#include <crvios/msckf/estimator_core.hpp>
#include <crvios/calibration_estimate.h>
#include <crvios/params.h>

#include <cmath>
#include <memory>
#include <vector>

#include "stages.hpp"

namespace {

using crvios::common::plugin::Cameras;
using crvios::common::plugin::FrameImages;
using crvios::common::plugin::StateEstimate;
using crvios::msckf::EstimatorCore;

class MsckfPlugin : public crvios::common::plugin::EstimatorPlugin {
 public:
  explicit MsckfPlugin(const crvios_estimator_config& config)
      : EstimatorPlugin(config, {"msckf", Cameras::MonoOrStereo, {}}) {
    frontend_ = declare_frontend({{20, 500, 150, true},
                                  {1, 16, 4, false},
                                  {1, 16, 5, false},
                                  {0.25, 1.0, 1.0, false},
                                  {5, 80, 15, false}});
    p_max_iterations_ =
        declare_canonical(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, {1, 20, 10, true, "triangulation LM iterations (Lambda)"});
    p_window_ = declare_canonical(CRVIOS_PARAM_BACKEND_WINDOW_SIZE, {5, 40, 20, false, "most camera clones in the window (W)"});
    p_feature_noise_ = declare_param({"filter.feature_noise_px", "feature observation noise std", "px", 0.1, 10.0, 1.0, false, true});
    p_chi2_scale_ = declare_param({"filter.chi2_scale", "scale of the 95% chi-square gate", "", 0.1, 100.0, 1.0, false, true});
    p_imu_noise_scale_ = declare_param({"filter.imu_noise_scale", "factor on the calibrated IMU noise densities", "", 0.5, 50.0, 2.0, false, false});
    p_min_track_ = declare_param({"filter.min_track_length", "clones that must see a feature before it is used", "", 2, 10, 3, true, false});
    p_calib_extrinsics_ = declare_param({"calibration.extrinsics", "estimate each camera's camera-IMU extrinsics online (1) or hold them (0)", "", 0, 1, 1, true, false});
    p_calib_rotation_std_ = declare_param({"calibration.extrinsic_rotation_std_deg", "prior std of each extrinsic rotation, per axis", "deg", 0.01, 10.0, 0.5, false, false});
    p_calib_translation_std_ = declare_param({"calibration.extrinsic_translation_std_mm", "prior std of each extrinsic translation, per axis", "mm", 0.1, 100.0, 10.0, false, false});
    p_calib_time_offset_ = declare_param({"calibration.time_offset", "estimate the camera-IMU time offset t_d online (1) or hold it (0)", "", 0, 1, 1, true, false});
    p_calib_time_offset_std_ = declare_param({"calibration.time_offset_std_ms", "prior std of t_d", "ms", 0.1, 100.0, 20.0, false, false});
  }

  int32_t on_start() override {
    const int32_t status = make_tracker(tracker_params(frontend_), tracker_);
    if (status != CRVIOS_OK) return status;
    crvios::msckf::EstimatorOptions opt;
    const crvios_imu_calibration& imu = calibration().imu;
    const double s = param(p_imu_noise_scale_);
    opt.filter.gyro_noise_density = s * imu.gyro_noise_density;
    opt.filter.accel_noise_density = s * imu.accel_noise_density;
    opt.filter.gyro_random_walk = s * imu.gyro_random_walk;
    opt.filter.accel_random_walk = s * imu.accel_random_walk;
    opt.filter.gravity = imu.gravity_magnitude;
    opt.filter.focal_px = rig().cam0.focal();
    opt.filter.feature_noise = param(p_feature_noise_) / rig().cam0.focal();
    opt.filter.chi2_scale = param(p_chi2_scale_);
    opt.filter.max_iterations = static_cast<int>(param(p_max_iterations_));
    opt.filter.window_size = static_cast<int>(param(p_window_));
    opt.filter.min_track_length = static_cast<int>(param(p_min_track_));
    crvios::msckf::OnlineCalibrationConfig& cal = opt.filter.calibration;
    cal.estimate_extrinsics = param(p_calib_extrinsics_) > 0.5;
    cal.extrinsic_rotation_std = param(p_calib_rotation_std_) * M_PI / 180.0;
    cal.extrinsic_translation_std = param(p_calib_translation_std_) * 1e-3;
    cal.estimate_time_offset = param(p_calib_time_offset_) > 0.5;
    cal.time_offset_std = param(p_calib_time_offset_std_) * 1e-3;
    cal.time_offset_s = 1e-9 * calibration().cameras[0].time_offset_ns;
    opt.init.gravity = imu.gravity_magnitude;
    core_ = std::make_unique<EstimatorCore>(opt, crvios::msckf::StereoRig{rig().T_i_c0, rig().T_i_c1, rig().stereo()});
    return CRVIOS_OK;
  }

  void on_param_changed(size_t index) override {
    if (!core_) return;  // before start: read in on_start
    if (apply_frontend_change(frontend_, index, param(index), *tracker_)) return;
    if (index == p_max_iterations_) core_->filter().set_max_iterations(static_cast<int>(param(index)));
    if (index == p_feature_noise_) core_->filter().set_feature_noise(param(index) / rig().cam0.focal());
    if (index == p_chi2_scale_) core_->filter().set_chi2_scale(param(index));
  }

  int32_t on_imu(const crvios_imu_sample& s) override {
    core_->add_imu(crvios::common::plugin::imu_from_abi(s));
    return CRVIOS_OK;
  }

  int32_t process(const FrameImages& images, crvios_frame_stats& stats) override {
    // Front-end and back-end totals here; the per-stage times (tracker stages,
    // filter parts) go to crvios.stage_times/1 through stage_index_.
    const int64_t fe0 = crvios::core::thread_cpu_ns();
    const Eigen::Matrix3d R_pred = prev_frame_ns_ >= 0 ? core_->predict_camera_rotation(prev_frame_ns_, images.t_ns)
                                                       : Eigen::Matrix3d::Identity();
    const std::vector<crvios::common::FeatureObservation>& obs =
        tracker_->process(images.t_ns, images.cam0, images.cam1, R_pred);
    features_.clear();
    features_.reserve(obs.size());
    for (const auto& o : obs) features_.push_back({o.id, o.n0, o.n1, o.stereo});
    const int64_t fe1 = crvios::core::thread_cpu_ns();
    const crvios::msckf::UpdateReport report = core_->process_frame(images.t_ns, features_);
    const int64_t be1 = crvios::core::thread_cpu_ns();
    prev_frame_ns_ = images.t_ns;

    crvios::common::plugin::add_tracker_stats(tracker_->stats(), rig().stereo(), stats);
    stage_index_.add(tracker_->stats(), report, stages());
    stats.features_used = report.features_used;
    stats.window_states = report.clones;
    stats.iterations = report.max_iterations_used;
    stats.frontend_ns = fe1 - fe0;
    stats.backend_ns = be1 - fe1;
    return CRVIOS_OK;
  }

  uint32_t tracking_status() const override { return core_->status(); }

  uint32_t calibration_estimated() const override {
    return (param(p_calib_extrinsics_) > 0.5 ? CRVIOS_CALIBRATION_EXTRINSICS : 0u) |
           (param(p_calib_time_offset_) > 0.5 ? CRVIOS_CALIBRATION_TIME_OFFSET : 0u);
  }

  std::optional<CalibrationEstimate> calibration_estimate() const override {
    if (!core_ || !core_->initialized()) return std::nullopt;
    CalibrationEstimate c;
    c.time_offset_s = core_->filter().time_offset_s();
    c.T_i_c[0] = core_->filter().rig().T_i_c0;
    c.T_i_c[1] = core_->filter().rig().T_i_c1;
    return c;
  }

  bool has_warm_start() const override { return true; }
  int32_t warm_start(const crvios::common::plugin::WarmStart& start) override {
    // Without the host's covariance: the static initializer's, whose zero
    // yaw and position terms make the given pose the world frame's gauge.
    core_->initialize_from(start.state, start.covariance ? *start.covariance
                                                         : core_->options().initial.covariance(
                                                               start.state.q_w_i.toRotationMatrix()));
    return CRVIOS_OK;
  }

  std::optional<StateEstimate> estimate() const override {
    if (!core_->initialized() || core_->last_frame_ns() < 0) return std::nullopt;
    // The filter's error convention is the ABI's: right perturbation, then dp in w.
    StateEstimate e{core_->filter().state(), core_->filter().pose_covariance(),
                    Eigen::Matrix<double, 15, 15>(core_->filter().covariance().topLeftCorner<15, 15>())};
    e.state.t_ns = core_->last_frame_ns();
    return e;
  }

 private:
  crvios::common::plugin::FrontendParams frontend_{};
  std::unique_ptr<crvios::common::StereoTracker> tracker_;
  std::unique_ptr<EstimatorCore> core_;
  std::vector<crvios::msckf::FeatureMeasurement> features_;
  int64_t prev_frame_ns_ = -1;
  size_t p_max_iterations_, p_window_, p_feature_noise_, p_chi2_scale_, p_imu_noise_scale_, p_min_track_;
  size_t p_calib_extrinsics_, p_calib_rotation_std_, p_calib_translation_std_, p_calib_time_offset_, p_calib_time_offset_std_;
  crvios::msckf::MsckfStages stage_index_{stages()};  // declares the stages
};

}  // namespace

CRVIOS_LIBRARY(crvios::sdk::estimator_entry<MsckfPlugin>(
    {"msckf", "Stereo MSCKF", "0.1.0", "crvios",
     "Stereo Multi-State Constraint Kalman Filter after S-MSCKF (Sun et al. 2018): FAST+KLT stereo front-end, "
     "error-state EKF with a sliding window of IMU-pose clones, observability-constrained propagation and update, "
     "inverse-depth LM triangulation, null-space projection, chi-square gating, two-clone pruning."}))
