// Step 1 of the dynamic initializer: metric cam0 poses over the window from
// stereo points and 3D-2D PnP (dynamic_init.hpp).
#include "crvios/optimization/dynamic_init.hpp"

#include <crvios/common/geometry/cv_pose.hpp>
#include <crvios/common/triangulation/inverse_depth.hpp>

#include <opencv2/calib3d.hpp>

#include <sstream>

namespace crvios::optimization {

namespace {

/// The stereo point of a feature in its cam0, when it triangulates in the
/// depth range with a small reprojection error in cam1.
std::optional<Eigen::Vector3d> stereo_point(const StereoFeature& f, const Eigen::Isometry3d& T_c1_c0,
                                            const DynamicInitOptions& options) {
  if (!f.stereo || !f.n0.allFinite() || !f.n1.allFinite()) return std::nullopt;
  std::vector<common::BearingObservation> obs(2);
  obs[0].xy = f.n0;
  obs[1].R_c_a = T_c1_c0.linear();
  obs[1].t_c_a = T_c1_c0.translation();
  obs[1].xy = f.n1;
  Eigen::Vector3d p_c0;
  if (!common::triangulate_linear(obs, &p_c0) || !p_c0.allFinite()) return std::nullopt;
  if (p_c0.z() < options.min_depth_m || p_c0.z() > options.max_depth_m) return std::nullopt;
  const Eigen::Vector3d p_c1 = T_c1_c0 * p_c0;
  if (p_c1.z() < options.min_depth_m) return std::nullopt;
  const double e0 = (p_c0.head<2>() / p_c0.z() - f.n0).norm() * options.focal_px;
  const double e1 = (p_c1.head<2>() / p_c1.z() - f.n1).norm() * options.focal_px;
  if (e0 > options.max_stereo_error_px || e1 > options.max_stereo_error_px) return std::nullopt;
  return p_c0;
}

}  // namespace

std::optional<WindowPoses> stereo_window_poses(const std::vector<WindowFrame>& frames, const Eigen::Isometry3d& T_c1_c0,
                                               const DynamicInitOptions& options, std::string& reason) {
  WindowPoses out;
  if (frames.empty()) {
    reason = "no frames";
    return std::nullopt;
  }
  out.T_r_c0.push_back(Eigen::Isometry3d::Identity());
  for (const StereoFeature& f : frames[0].features)
    if (const auto p = stereo_point(f, T_c1_c0, options)) out.points_r.emplace(f.id, *p);
  if (static_cast<int>(out.points_r.size()) < options.min_points) {
    std::ostringstream s;
    s << "too few stereo points in the first frame (" << out.points_r.size() << " < " << options.min_points << ")";
    reason = s.str();
    return std::nullopt;
  }
  out.min_inliers = static_cast<int>(out.points_r.size());
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  // The previous pose is the guess: frames 1/20 s apart move little.
  cv::Mat rvec = cv::Mat::zeros(3, 1, CV_64F), tvec = cv::Mat::zeros(3, 1, CV_64F);
  for (size_t k = 1; k < frames.size(); ++k) {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    for (const StereoFeature& f : frames[k].features) {
      const auto it = out.points_r.find(f.id);
      if (it == out.points_r.end() || !f.n0.allFinite()) continue;
      object.emplace_back(it->second.x(), it->second.y(), it->second.z());
      image.emplace_back(f.n0.x(), f.n0.y());
    }
    std::vector<int> inliers;
    bool ok = static_cast<int>(object.size()) >= options.min_points;
    if (ok)
      ok = cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, /*useExtrinsicGuess=*/true, 100,
                              static_cast<float>(options.ransac_px / options.focal_px), 0.99, inliers,
                              cv::SOLVEPNP_ITERATIVE);
    if (!ok || static_cast<int>(inliers.size()) < options.min_points) {
      std::ostringstream s;
      s << "frame " << k << " of the window: " << inliers.size() << " PnP inliers of " << object.size()
        << " points (" << options.min_points << " needed)";
      reason = s.str();
      return std::nullopt;
    }
    out.min_inliers = std::min(out.min_inliers, static_cast<int>(inliers.size()));
    const Eigen::Isometry3d T_c_r = common::isometry_from_rvec_tvec(rvec, tvec);
    if (!T_c_r.matrix().allFinite()) {
      reason = "non-finite PnP pose";
      return std::nullopt;
    }
    const Eigen::Isometry3d T_r_c = T_c_r.inverse();
    out.T_r_c0.push_back(T_r_c);
    // Points first triangulated here carry the window on past tracks that end.
    for (const StereoFeature& f : frames[k].features)
      if (out.points_r.find(f.id) == out.points_r.end())
        if (const auto p = stereo_point(f, T_c1_c0, options)) out.points_r.emplace(f.id, T_r_c * *p);
  }
  return out;
}

}  // namespace crvios::optimization
