// Vision-only structure from motion over the initialization window (private
// to vins_core), after VINS-Mono Sec. V-A. Everything is in normalized image
// coordinates of cam0 (no camera model) and up to one global scale.
//
// Frames: c0 is the camera of the reference frame l (R_c0_c0 = I,
// p_c0_c0 = 0); the scale gauge is |p_c0_cn| = 1 with n the newest frame.
// Internally the cameras are kept as world-to-camera transforms
// (R_c_c0, t_c_c0: p_c = R_c_c0 p_c0 + t_c_c0) because that is what a
// projection needs; the solution is handed out as camera-to-c0 poses.
#pragma once

#include <crvios/vins/frame_features.hpp>
#include <crvios/vins/initialization/initializer.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace crvios::vins::init {

/// A camera of the window as the transform from c0 into it.
struct CameraFromC0 {
  Eigen::Matrix3d R_c_c0 = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_c_c0 = Eigen::Vector3d::Zero();
};

/// Relative pose of the reference frame l and the newest frame n from the
/// essential matrix: p_cn = R_cn_cl p_cl + t_cn_cl, |t_cn_cl| = 1.
struct ReferencePair {
  std::size_t reference = 0;
  Eigen::Matrix3d R_cn_cl = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_cn_cl = Eigen::Vector3d::Zero();
};

/// Average image displacement between two frames over their common
/// features, sum_k |n_a,k - n_b,k| / K in normalized units (rotation not
/// compensated, as VINS-Mono); `common` receives K. Zero when K = 0.
double average_parallax(const FrameFeatures& a, const FrameFeatures& b, std::size_t* common);

/// Picks l = the oldest frame with at least options.min_correspondences
/// features in common with the newest one, an average parallax of at least
/// options.min_parallax, and an essential matrix (five-point RANSAC at
/// options.essential_threshold, identity K) with at least
/// options.min_essential_inliers inliers in front of both cameras.
/// Precondition: frames.size() >= 2. On failure writes the reason of the
/// most promising candidate.
std::optional<ReferencePair> find_reference_pair(const std::vector<const FrameFeatures*>& frames,
                                                 const InitOptions& options, std::string& reason);

/// Linear multi-view triangulation (common::triangulate_linear) of one
/// track from the frames in `cameras` that are solved; p_c0 accepted when it
/// has >= 2 observations, the largest angle between its rays is at least
/// min_ray_angle_rad (a short baseline gives a depth dominated by noise),
/// and its depth is positive in every observing solved camera.
std::optional<Eigen::Vector3d> triangulate_track(uint64_t id, const std::vector<const FrameFeatures*>& frames,
                                                 const std::vector<std::optional<CameraFromC0>>& cameras,
                                                 double min_ray_angle_rad);

/// Camera of one frame from the already triangulated points by iterative
/// PnP (cv::solvePnP, identity K) started at `guess` (the neighbour's
/// pose). Needs options.min_pnp_points points seen in the frame, and as
/// many in front of the solved camera; `index` only names the frame in the
/// reason.
std::optional<CameraFromC0> solve_pnp(const FrameFeatures& frame, std::size_t index,
                                      const std::map<uint64_t, Eigen::Vector3d>& p_c0, const CameraFromC0& guess,
                                      const InitOptions& options, std::string& reason);

/// Bundle adjustment of every camera and point on the normalized
/// reprojection error r = pi(R_c_c0 p_c0 + t_c_c0) - n, pi(x) = x.xy / x.z,
/// with a Huber loss. Gauge: frame `reference`'s camera fixed (R = I,
/// t = 0); the scale is left free in the solve (the one direction of zero
/// gradient, which the damping of Levenberg-Marquardt leaves alone) and
/// restored afterwards to |t_cn_c0| = 1 by scaling every translation and
/// point, n the newest frame. Afterwards
/// drops the points behind an observing camera. Returns the RMS of the
/// reprojection errors (per 2D error, normalized units) over the remaining
/// observations, or nullopt if Ceres gives no usable solution.
std::optional<double> bundle_adjust(const std::vector<const FrameFeatures*>& frames, std::size_t reference,
                                    std::vector<CameraFromC0>& cameras, std::map<uint64_t, Eigen::Vector3d>& p_c0,
                                    int max_iterations);

struct SfmSolution {
  std::size_t reference = 0;
  std::vector<Eigen::Quaterniond> q_c0_c;  ///< per frame, camera to c0
  std::vector<Eigen::Vector3d> p_c0_c;     ///< per frame, camera centre in c0 (SfM units)
  std::map<uint64_t, Eigen::Vector3d> p_c0_landmarks;
  double reprojection_rms = 0.0;  ///< normalized units, after the bundle adjustment
};

/// The whole SfM of VINS-Mono Sec. V-A: reference pair, triangulation, PnP
/// forwards from l + 1 to n - 1 and backwards from l - 1 to 0 (each frame
/// started at its neighbour's pose, every newly two-view-visible track
/// triangulated after each frame), bundle adjustment, then refused when its
/// RMS exceeds options.max_sfm_reprojection_rms.
/// Precondition: frames.size() >= 2.
std::optional<SfmSolution> solve_sfm(const std::vector<const FrameFeatures*>& frames, const InitOptions& options,
                                     std::string& reason);

}  // namespace crvios::vins::init
