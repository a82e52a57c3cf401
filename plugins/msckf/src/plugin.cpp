// The msckf estimator plugin: H6's stereo front-end feeding the MSCKF core,
// behind the crvios C ABI (through the C++ SDK).
#include <crvios/common/camera/camera_model.hpp>
#include <crvios/common/frontend/stereo_tracker.hpp>
#include <crvios/common/frontend/thread_cpu_time.hpp>
#include <crvios/msckf/estimator_core.hpp>
#include <crvios/sdk/plugin.hpp>

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <opencv2/core.hpp>
#include <string>

#include "stages.hpp"

namespace {

using crvios::common::CameraModel;
using crvios::common::StereoTracker;
using crvios::common::TrackerParams;
using crvios::msckf::EstimatorCore;

Eigen::Isometry3d isometry_from_row_major(const double (&m)[16]) {
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = m[4 * r + c];
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(Eigen::Matrix3d(T.block<3, 3>(0, 0))).normalized().toRotationMatrix();
  out.translation() = T.block<3, 1>(0, 3);
  return out;
}

class MsckfPlugin : public crvios::sdk::Estimator {
 public:
  explicit MsckfPlugin(const crvios_estimator_config& config) : Estimator(config) {
    parse_config(config.config_json);
    const crvios_calibration& calib = calibration();
    if (calib.camera_count < 1) throw crvios::sdk::ConfigError("msckf needs at least one camera in the calibration");
    stereo_ = calib.camera_count >= 2;
    try {
      cam0_.emplace(CameraModel::from_abi(calib.cameras[0]));
      if (stereo_) cam1_.emplace(CameraModel::from_abi(calib.cameras[1]));
    } catch (const std::exception& e) {
      throw crvios::sdk::ConfigError(std::string("msckf: bad camera calibration: ") + e.what());
    }
    const crvios_imu_calibration& imu = calib.imu;
    if (!(imu.gyro_noise_density > 0 && imu.accel_noise_density > 0 && imu.gyro_random_walk > 0 &&
          imu.accel_random_walk > 0 && imu.gravity_magnitude > 5 && imu.gravity_magnitude < 15))
      throw crvios::sdk::ConfigError(
          "msckf: the IMU calibration needs positive noise densities and random walks and a gravity in (5, 15) m/s^2");
    rig_.T_i_c0 = isometry_from_row_major(calib.cameras[0].T_i_c);
    rig_.T_i_c1 = stereo_ ? isometry_from_row_major(calib.cameras[1].T_i_c) : rig_.T_i_c0;
    rig_.stereo = stereo_;

    p_max_features_ = declare_param({"frontend.max_features", "most features tracked per frame (Phi)", "", 20, 500, 150, true, true});
    p_grid_rows_ = declare_param({"frontend.grid_rows", "detection grid rows", "", 1, 16, 4, true, false});
    p_grid_cols_ = declare_param({"frontend.grid_cols", "detection grid columns", "", 1, 16, 5, true, false});
    p_image_scale_ = declare_param({"frontend.image_scale", "image resolution factor (r)", "", 0.25, 1.0, 1.0, false, false});
    p_fast_threshold_ = declare_param({"frontend.fast_threshold", "FAST corner threshold", "", 5, 80, 15, true, false});
    p_max_iterations_ = declare_param({"backend.max_iterations", "triangulation LM iterations (Lambda)", "", 1, 20, 10, true, true});
    p_window_ = declare_param({"backend.window_size", "most camera clones in the window (W)", "", 5, 40, 20, true, false});
    p_feature_noise_ = declare_param({"filter.feature_noise_px", "feature observation noise std", "px", 0.1, 10.0, 1.0, false, true});
    p_chi2_scale_ = declare_param({"filter.chi2_scale", "scale of the 95% chi-square gate", "", 0.1, 100.0, 1.0, false, true});
    p_imu_noise_scale_ = declare_param({"filter.imu_noise_scale", "factor on the calibrated IMU noise densities", "", 0.5, 50.0, 2.0, false, false});
    p_min_track_ = declare_param({"filter.min_track_length", "clones that must see a feature before it is used", "", 2, 10, 3, true, false});
  }

  uint32_t images_required() const override { return stereo_ ? 2u : 1u; }

  int32_t on_start() override {
    TrackerParams tp;
    tp.max_features = static_cast<int>(param(p_max_features_));
    tp.grid_rows = static_cast<int>(param(p_grid_rows_));
    tp.grid_cols = static_cast<int>(param(p_grid_cols_));
    tp.image_scale = param(p_image_scale_);
    tp.fast_threshold = static_cast<int>(param(p_fast_threshold_));
    const Eigen::Isometry3d T_c1_c0 = rig_.T_i_c1.inverse() * rig_.T_i_c0;
    try {
      tracker_ = std::make_unique<StereoTracker>(*cam0_, cam1_, T_c1_c0, tp);
    } catch (const std::exception& e) {
      return fail(std::string("msckf: front-end refused its parameters: ") + e.what(), CRVIOS_ERR_BAD_CONFIG);
    }
    crvios::msckf::EstimatorOptions opt;
    const crvios_imu_calibration& imu = calibration().imu;
    const double s = param(p_imu_noise_scale_);
    opt.filter.gyro_noise_density = s * imu.gyro_noise_density;
    opt.filter.accel_noise_density = s * imu.accel_noise_density;
    opt.filter.gyro_random_walk = s * imu.gyro_random_walk;
    opt.filter.accel_random_walk = s * imu.accel_random_walk;
    opt.filter.gravity = imu.gravity_magnitude;
    opt.filter.focal_px = cam0_->focal();
    opt.filter.feature_noise = param(p_feature_noise_) / cam0_->focal();
    opt.filter.chi2_scale = param(p_chi2_scale_);
    opt.filter.max_iterations = static_cast<int>(param(p_max_iterations_));
    opt.filter.window_size = static_cast<int>(param(p_window_));
    opt.filter.min_track_length = static_cast<int>(param(p_min_track_));
    opt.init.gravity = imu.gravity_magnitude;
    core_ = std::make_unique<EstimatorCore>(opt, rig_);
    return CRVIOS_OK;
  }

  void on_param_changed(size_t index) override {
    if (!core_) return;  // before start: read in on_start
    if (index == p_max_features_) tracker_->set_max_features(static_cast<int>(param(index)));
    if (index == p_max_iterations_) core_->filter().set_max_iterations(static_cast<int>(param(index)));
    if (index == p_feature_noise_) core_->filter().set_feature_noise(param(index) / cam0_->focal());
    if (index == p_chi2_scale_) core_->filter().set_chi2_scale(param(index));
  }

  int32_t on_imu(const crvios_imu_sample& s) override {
    crvios::common::ImuMeasurement m;
    m.t_ns = s.t_ns;
    m.gyro = Eigen::Vector3d(s.gyro_i[0], s.gyro_i[1], s.gyro_i[2]);
    m.accel = Eigen::Vector3d(s.accel_i[0], s.accel_i[1], s.accel_i[2]);
    core_->add_imu(m);
    return CRVIOS_OK;
  }

  int32_t on_frame(const crvios_frame& f) override {
    const crvios_image* left = nullptr;
    const crvios_image* right = nullptr;
    for (uint32_t k = 0; k < f.image_count; ++k) {
      if (f.images[k].camera_index == 0) left = &f.images[k];
      if (f.images[k].camera_index == 1) right = &f.images[k];
    }
    if (left == nullptr || (stereo_ && right == nullptr))
      return fail("msckf: a frame needs the images of camera 0" + std::string(stereo_ ? " and camera 1" : ""),
                  CRVIOS_ERR_INVALID_ARGUMENT);
    // Borrowed buffers wrapped without copying; the tracker copies what it keeps.
    const cv::Mat img0(static_cast<int>(left->height), static_cast<int>(left->width), CV_8UC1,
                       const_cast<uint8_t*>(left->data), left->stride_bytes);
    cv::Mat img1;
    if (stereo_)
      img1 = cv::Mat(static_cast<int>(right->height), static_cast<int>(right->width), CV_8UC1,
                     const_cast<uint8_t*>(right->data), right->stride_bytes);

    const int64_t fe0 = crvios::common::thread_cpu_ns();
    const Eigen::Matrix3d R_pred =
        prev_frame_ns_ >= 0 ? core_->predict_camera_rotation(prev_frame_ns_, f.t_ns) : Eigen::Matrix3d::Identity();
    const std::vector<crvios::common::FeatureObservation>& obs = tracker_->process(f.t_ns, img0, img1, R_pred);
    features_.clear();
    features_.reserve(obs.size());
    for (const auto& o : obs) features_.push_back({o.id, o.n0, o.n1, o.stereo});
    const int64_t fe1 = crvios::common::thread_cpu_ns();
    const crvios::msckf::UpdateReport report = core_->process_frame(f.t_ns, features_);
    const int64_t be1 = crvios::common::thread_cpu_ns();
    prev_frame_ns_ = f.t_ns;

    const crvios::common::TrackerStats& ts = tracker_->stats();
    stage_index_.add(ts, report, stages());
    stats_ = crvios_frame_stats{};
    stats_.struct_size = sizeof stats_;
    stats_.t_ns = f.t_ns;
    stats_.features_detected = ts.detected;
    stats_.features_tracked = ts.tracked;
    stats_.features_stereo_matched = stereo_ ? ts.stereo_matched : -1;
    stats_.features_used = report.features_used;
    stats_.window_states = report.clones;
    stats_.iterations = report.max_iterations_used;
    stats_.frontend_ns = fe1 - fe0;
    stats_.backend_ns = be1 - fe1;
    have_stats_ = true;
    return CRVIOS_OK;
  }

  int32_t on_state(crvios_state& out) override {
    out.status = core_ ? core_->status() : CRVIOS_TRACKING_INITIALIZING;
    if (!core_ || !core_->initialized() || core_->last_frame_ns() < 0) return CRVIOS_NOT_READY;
    const crvios::msckf::ImuState& s = core_->filter().state();
    out.t_ns = core_->last_frame_ns();
    for (int k = 0; k < 3; ++k) {
      out.p_w_i[k] = s.p_w_i[k];
      out.v_w_i[k] = s.v_w_i[k];
      out.bias_gyro[k] = s.b_g[k];
      out.bias_accel[k] = s.b_a[k];
    }
    const Eigen::Quaterniond q = s.q_w_i.normalized();
    out.q_w_i[0] = q.x();
    out.q_w_i[1] = q.y();
    out.q_w_i[2] = q.z();
    out.q_w_i[3] = q.w();
    // The filter's error convention is the ABI's: right perturbation, then dp in w.
    const Eigen::Matrix<double, 6, 6> C = core_->filter().pose_covariance();
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) out.covariance_pose[6 * r + c] = C(r, c);
    out.flags = CRVIOS_STATE_POSE_VALID | CRVIOS_STATE_VELOCITY_VALID | CRVIOS_STATE_BIASES_VALID |
                CRVIOS_STATE_COVARIANCE_VALID;
    return CRVIOS_OK;
  }

  int32_t on_frame_stats(crvios_frame_stats& out) override {
    if (!have_stats_) return CRVIOS_NOT_READY;
    out = stats_;
    return CRVIOS_OK;
  }

 private:
  static void parse_config(const char* text) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text ? text : "{}");
    } catch (const std::exception& e) {
      throw crvios::sdk::ConfigError(std::string("msckf: config is not valid JSON: ") + e.what());
    }
    if (!j.is_object()) throw crvios::sdk::ConfigError("msckf: config must be a JSON object");
    if (!j.empty())
      throw crvios::sdk::ConfigError("msckf: unknown config key '" + j.begin().key() +
                                     "' (msckf takes no config keys; its settings are parameters)");
  }

  bool stereo_ = true;
  std::optional<CameraModel> cam0_, cam1_;
  crvios::msckf::StereoRig rig_;
  std::unique_ptr<StereoTracker> tracker_;
  std::unique_ptr<EstimatorCore> core_;
  crvios::msckf::MsckfStages stage_index_{stages()};  // declares the stages
  std::vector<crvios::msckf::FeatureMeasurement> features_;
  int64_t prev_frame_ns_ = -1;
  crvios_frame_stats stats_{};
  bool have_stats_ = false;
  size_t p_max_features_, p_grid_rows_, p_grid_cols_, p_image_scale_, p_fast_threshold_, p_max_iterations_, p_window_,
      p_feature_noise_, p_chi2_scale_, p_imu_noise_scale_, p_min_track_;
};

}  // namespace

CRVIOS_LIBRARY(crvios::sdk::estimator_entry<MsckfPlugin>(
    {"msckf", "Stereo MSCKF", "0.1.0", "crvios",
     "Stereo Multi-State Constraint Kalman Filter after S-MSCKF (Sun et al. 2018): FAST+KLT stereo front-end, "
     "error-state EKF with a sliding window of IMU-pose clones, observability-constrained propagation and update, "
     "inverse-depth LM triangulation, null-space projection, chi-square gating, two-clone pruning."}))
