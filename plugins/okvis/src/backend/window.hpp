// The window's states and landmarks as the optimizer sees them. Parameter
// blocks live in heap objects that never move (priors refer to blocks by
// address), frames in time order.
#pragma once

#include <crvios/common/imu/nav_state.hpp>
#include <crvios/core/camera/camera_model.hpp>
#include <crvios/okvis/keypoints.hpp>
#include <crvios/optimization/imu_preintegration.hpp>
#include <crvios/optimization/marginalization.hpp>
#include <crvios/optimization/pose_manifold.hpp>

#include <array>
#include <deque>
#include <map>
#include <memory>
#include <vector>

namespace crvios::okvis::backend {

struct Frame {
  int64_t t_ns = 0;
  std::array<double, 7> pose{0, 0, 0, 0, 0, 0, 1};  ///< [p_w_i, q_w_i xyzw]
  std::array<double, 9> speed_bias{};               ///< [v_w_i, b_g, b_a]
  bool has_speed_bias = true;  ///< false once the frame left the IMU window (a keyframe keeps its pose)
  bool keyframe = false;
  /// IMU from the previous frame of the window; null once marginalized.
  std::shared_ptr<optimization::ImuPreintegration> imu_from_prev;
  std::array<ImageFeatures, 2> images;  ///< cam0, cam1

  common::NavState nav_state() const;
  void set_nav_state(const common::NavState& s);
  optimization::ImuBias bias() const;
  Eigen::Isometry3d T_w_i() const;
};

struct Observation {
  Frame* frame;
  int cam;       ///< 0 or 1
  int keypoint;  ///< index in frame->images[cam]
  Eigen::Vector2d uv;
  double sigma_px;
};

struct Landmark {
  uint64_t id = 0;
  std::array<double, 3> p_w{};
  cv::Mat first_descriptor, last_descriptor;
  std::vector<Observation> observations;
  /// In the optimization: at least two observations.
  bool active() const { return observations.size() >= 2; }
  bool observed_by(const Frame* f) const;
};

/// A prior and the blocks it is attached to.
struct Prior {
  std::unique_ptr<optimization::MarginalizationPrior> cost;
  std::vector<double*> blocks;
  bool touches(const double* block) const;
};

struct Rig {
  std::shared_ptr<const core::CameraModel> cam[2];
  std::array<double, 7> T_i_c[2];  ///< extrinsic pose blocks [p_i_c, q_i_c xyzw]
  Eigen::Isometry3d T_i_c_iso[2];  ///< the same, kept equal to the blocks by sync()
  /// Refreshes T_i_c_iso from the blocks (after a solve moved them).
  void sync();
};

/// Everything the estimator keeps between frames.
struct Window {
  std::deque<std::unique_ptr<Frame>> frames;  ///< oldest first
  std::map<uint64_t, std::unique_ptr<Landmark>> landmarks;
  std::vector<Prior> priors;
  uint64_t next_landmark_id = 1;

  Frame& newest() { return *frames.back(); }
  const Frame& newest() const { return *frames.back(); }
  int keyframe_count() const;
  int imu_frame_count() const;
  void clear();
  /// Removes every observation of `f` (and the landmarks left without any).
  void drop_observations(const Frame* f);
  /// Removes one observation and unlinks its keypoint.
  void drop_observation(Landmark& lm, size_t index);
  void add_observation(Landmark& lm, Frame& f, int cam, int keypoint, double sigma_px_at_reference);
  void erase_empty_landmarks();
};

struct SolveSettings {
  bool estimate_extrinsics = false;  ///< false: the rig's blocks are constant
  double cauchy_scale = 1.0;
  int max_iterations = 10;
  double max_time_s = 0.03;
  Eigen::Vector3d g_w{0.0, 0.0, -9.81};
};

struct SolveResult {
  int iterations = 0;
  int landmarks = 0;
  bool usable = false;
};

/// One Ceres solve over the whole window: IMU factors between consecutive
/// IMU-window frames, point reprojection factors of the active landmarks
/// (Cauchy), the priors.
SolveResult solve_window(Window& w, Rig& rig, const SolveSettings& s);

/// Drops the observations whose whitened residual exceeds max_sigmas, and
/// landmarks behind a camera; returns how many observations went.
int remove_outliers(Window& w, Rig& rig, double max_sigmas);

/// What leaves the window in one marginalization step.
struct Departure {
  std::vector<Frame*> poses;        ///< pose blocks marginalized
  std::vector<Frame*> speed_biases; ///< speed-and-bias blocks marginalized
  std::vector<Landmark*> landmarks; ///< active landmarks marginalized with all their observations
};

/// Marginalizes `d` into a new prior (the IMU factors into the departing
/// speed-and-bias blocks, the landmarks' reprojection factors and every
/// prior touching a departing block go in), replacing the priors it
/// consumed. Observations on a departing pose of a landmark that stays must
/// have been dropped before. Does not remove anything from the window.
void marginalize(Window& w, Rig& rig, const Departure& d, double cauchy_scale, const Eigen::Vector3d& g_w);

/// A prior on a new first frame: position and yaw held (the gauge), roll
/// and pitch, velocity and biases with the given standard deviations.
Prior initial_prior(Frame& f, double sigma_tilt, double sigma_v, double sigma_bg, double sigma_ba);

/// A prior holding each camera's extrinsic block near its current value:
/// translation and rotation with the given standard deviations per axis.
Prior extrinsic_prior(Rig& rig, double sigma_rot_rad, double sigma_trans_m);

}  // namespace crvios::okvis::backend
