// Stereo Multi-State Constraint Kalman Filter (Mourikis & Roumeliotis, ICRA
// 2007; stereo and observability-constrained after Sun et al., RA-L 2018).
//
// State: the IMU state x_I = (q_w_i, p_w_i, v_w_i, b_g, b_a), the online
// calibration (online_calibration.hpp: t_d, then the extrinsics of cam0 and
// cam1, each only when estimated) and a window of clones of the IMU pose
// (q_w_i, p_w_i) at past image times (on the IMU clock). Error state, in
// this order: IMU [dtheta 0..2, dp 3..5, dv 6..8, db_g 9..11, db_a 12..14],
// the calibration (1 for t_d, 6 per camera [dphi, dp]), then 6 per clone
// [dtheta, dp], oldest clone first. Orientation errors are
// right perturbations in the body frame, R_w_i = R_hat * Exp(dtheta); dp and
// dv are in w. That is the ABI's pose-covariance convention, so the first
// 6x6 block is what get_state reports.
//
// Observability: the OC-EKF of Hesch et al. as msckf_vio uses it. The state
// transition and the measurement Jacobians are projected so that the four
// unobservable directions (global position, yaw about gravity) computed at
// the propagated ("null-space") estimates stay in their null space, so yaw
// and position variances never shrink from visual updates.
#pragma once

#include <crvios/common/imu/nav_state.hpp>
#include <crvios/common/imu/propagation.hpp>
#include <crvios/msckf/online_calibration.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <unordered_map>
#include <vector>

namespace crvios::msckf {

/// Camera extrinsics of the rig (estimated online when the calibration says so).
struct StereoRig {
  Eigen::Isometry3d T_i_c0 = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_i_c1 = Eigen::Isometry3d::Identity();
  bool stereo = true;
};

struct FilterConfig {
  // Continuous-time IMU noise (from the calibration), already scaled.
  double gyro_noise_density = 1.6968e-4;  ///< rad/s/sqrt(Hz)
  double gyro_random_walk = 1.9393e-5;    ///< rad/s^2/sqrt(Hz)
  double accel_noise_density = 2.0e-3;    ///< m/s^2/sqrt(Hz)
  double accel_random_walk = 3.0e-3;      ///< m/s^3/sqrt(Hz)
  double gravity = 9.81;
  double feature_noise = 1.0 / 460.0;  ///< std of an observation, normalized units
  int window_size = 20;                ///< most clones; two are pruned when reached
  int max_iterations = 10;             ///< triangulation LM iterations
  int min_track_length = 3;            ///< clones observing a feature before it is used
  double chi2_scale = 1.0;             ///< scales the 95 % chi-square thresholds
  double min_depth = 0.15;             ///< m
  double max_depth = 40.0;             ///< m
  double max_rms_error_px = 3.0;       ///< triangulation reprojection RMS, pixels
  double focal_px = 460.0;             ///< converts pixel thresholds to normalized units
  double min_parallax_deg = 0.0;       ///< least angle between a feature's rays; 0 disables
  double prune_angle_rad = 0.2618;     ///< S-MSCKF redundancy test (15 deg)
  double prune_distance_m = 0.4;
  OnlineCalibrationConfig calibration;  ///< before start
};

/// One feature seen in the current frame.
struct FeatureMeasurement {
  uint64_t id = 0;
  Eigen::Vector2d n0 = Eigen::Vector2d::Zero();  ///< cam0 normalized undistorted
  Eigen::Vector2d n1 = Eigen::Vector2d::Zero();  ///< cam1, valid when stereo
  bool stereo = false;
};

/// The filter's IMU state is the shared navigation state.
using ImuState = common::NavState;

/// What one frame's update did.
struct UpdateReport {
  int features_in_frame = 0;
  int features_lost = 0;          ///< tracks that ended this frame
  int features_used = 0;          ///< passed triangulation and the chi-square gate
  int rejected_triangulation = 0;
  int rejected_chi2 = 0;
  int rows = 0;                   ///< residual rows before compression
  int max_iterations_used = 0;    ///< most LM iterations of one triangulation
  int clones = 0;                 ///< after the frame
  bool update_applied = false;
  bool update_refused = false;    ///< a non-finite correction was refused
  // Thread CPU time of the disjoint parts of process_frame (the back-end
  // stages the plugin reports), 0 for a part that did not run.
  int64_t propagation_ns = 0;  ///< propagation to the frame time and the new clone
  int64_t features_ns = 0;     ///< triangulation, residuals and gating of the tracks that ended
  int64_t pruning_ns = 0;      ///< residuals of the pruned clones' features, clone removal
  int64_t update_ns = 0;       ///< the EKF update (compression, gain, covariance)
};

class Filter {
 public:
  static constexpr int kImuDim = 15;
  static constexpr int kCloneDim = 6;

  Filter(FilterConfig config, StereoRig rig);

  /// Starts the filter at a state with a 15x15 covariance (IMU order above).
  /// `last_imu` is the most recent sample at or before state.t_ns.
  void initialize(const ImuState& state, const Eigen::Matrix<double, 15, 15>& P_imu,
                  const common::ImuMeasurement& last_imu);
  bool initialized() const { return initialized_; }

  /// Propagates to a new IMU sample (after initialize). Samples at or before
  /// the state time only replace the held measurement.
  void add_imu(const common::ImuMeasurement& m);

  /// Propagates to t_ns (holding the last IMU sample), clones, and updates
  /// with the features that ended or fill the window. Features: those the
  /// front-end sees in this frame.
  UpdateReport process_frame(int64_t t_ns, const std::vector<FeatureMeasurement>& features);

  /// Online settings (take effect at the next frame).
  void set_max_iterations(int n) { config_.max_iterations = n; }
  void set_feature_noise(double sigma_normalized) { config_.feature_noise = sigma_normalized; }
  void set_chi2_scale(double s) { config_.chi2_scale = s; }
  const FilterConfig& config() const { return config_; }

  const ImuState& state() const { return imu_; }
  const Eigen::MatrixXd& covariance() const { return P_; }
  /// [dtheta, dp] of the IMU pose, the ABI's order and convention.
  Eigen::Matrix<double, 6, 6> pose_covariance() const { return P_.topLeftCorner<6, 6>(); }
  /// Variance of the yaw error about world z, rad^2 (from the body-frame dtheta).
  double yaw_variance() const;
  int clone_count() const { return static_cast<int>(clones_.size()); }
  /// The rig with the current extrinsic estimates.
  const StereoRig& rig() const { return rig_; }
  /// The current t_d estimate (the configured value when not estimated), s.
  double time_offset_s() const { return t_d_; }
  /// Size of the calibration block; its first index is kImuDim.
  int calibration_dim() const { return static_cast<int>(clone0_ - kImuDim); }
  /// Index of t_d in the error state, -1 when not estimated.
  int time_offset_index() const { return td_index_; }
  /// Index of camera cam's extrinsic block, -1 when not estimated.
  int extrinsics_index(int cam) const { return ext_index_[cam == 0 ? 0 : 1]; }
  size_t tracked_feature_count() const { return features_.size(); }

 private:
  /// How a clone ahead of the newest IMU sample (t_d > 0) was extrapolated,
  /// kept until the samples through its image time arrive (refine_clone).
  struct Extrapolation {
    common::NavState from;         ///< the IMU state it was shifted from
    common::NavState null_from;    ///< its null-space estimates
    common::ImuMeasurement held;   ///< newest sample at or before from.t_ns
    int64_t t_image_ns = 0;        ///< from.t_ns + dt with the t_d it was built with
    Eigen::Quaterniond q_w_i;      ///< the extrapolated pose
    Eigen::Vector3d p_w_i;
  };
  struct Clone {
    uint64_t id;
    int64_t t_ns;
    Eigen::Quaterniond q_w_i;
    Eigen::Vector3d p_w_i;
    // First (propagated) estimates for the observability constraint.
    Eigen::Quaterniond q_null;
    Eigen::Vector3d p_null;
    std::optional<Extrapolation> extrapolated;  ///< set until refined
  };
  struct Observation {
    Eigen::Vector2d n0, n1;
    bool stereo;
  };
  struct Feature {
    std::map<uint64_t, Observation> obs;  ///< by clone id
    bool triangulated = false;
    Eigen::Vector3d p_w = Eigen::Vector3d::Zero();
  };
  /// Null-space-projected residual of one feature.
  struct FeatureResidual {
    Eigen::MatrixXd H;            ///< rows x (calibration_dim + 6 * clones involved)
    Eigen::VectorXd r;
    std::vector<int> clone_slots; ///< clone index per 6-column block
  };

  void propagate_step(const common::ImuMeasurement& m0, const common::ImuMeasurement& m1);
  void augment(uint64_t clone_id, int64_t t_ns);
  /// Replaces a clone's extrapolation by the integration of the samples
  /// through its image time, once they cover it.
  void refine_clone(size_t slot);
  void apply_calibration_correction(const Eigen::VectorXd& dx);
  /// Mean raw gyro and accel of the samples over [t0_ns, t1_ns] widened by
  /// 10 ms each side, the part after the state time moved before the window
  /// (the held sample when there are none).
  std::pair<Eigen::Vector3d, Eigen::Vector3d> mean_imu(int64_t t0_ns, int64_t t1_ns) const;
  bool triangulate(Feature& f, int* iterations);
  bool feature_residual(const Feature& f, const std::vector<uint64_t>& clone_ids, FeatureResidual* out) const;
  bool gate(const FeatureResidual& fr) const;
  bool apply_update(const std::vector<FeatureResidual>& residuals, UpdateReport* report);
  void use_lost_features(const std::vector<FeatureMeasurement>& current, std::vector<FeatureResidual>* out,
                         UpdateReport* report);
  void prune_clones(std::vector<FeatureResidual>* out, UpdateReport* report);
  std::vector<size_t> redundant_clones() const;
  void remove_clones(const std::vector<size_t>& slots);
  int clone_slot(uint64_t id) const;
  double chi2_threshold(int dof) const;

  FilterConfig config_;
  StereoRig rig_;
  bool initialized_ = false;
  Eigen::Index clone0_ = kImuDim;  ///< first clone index (after the calibration block)
  int td_index_ = -1;
  int ext_index_[2] = {-1, -1};
  double t_d_ = 0.0;
  ImuState imu_;
  common::ImuMeasurement last_imu_;
  std::deque<common::ImuMeasurement> recent_imu_;  ///< the last 0.2 s, for shifted clones
  // Null-space estimates of the IMU state after the latest propagation.
  Eigen::Quaterniond q_null_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_null_ = Eigen::Vector3d::Zero(), v_null_ = Eigen::Vector3d::Zero();
  Eigen::MatrixXd P_;
  std::vector<Clone> clones_;
  std::unordered_map<uint64_t, Feature> features_;
  uint64_t next_clone_id_ = 0;
  std::vector<double> chi2_table_;
  std::vector<size_t> pending_removal_;  ///< clone slots the current frame prunes
  Eigen::Vector3d g_w_;
  Eigen::Matrix<double, 12, 12> Qc_;
};

}  // namespace crvios::msckf
