// The two geometric steps the incremental SfM alternates: a track's point
// from the solved cameras, and a camera from the solved points.
#include "sfm.hpp"

#include <crvios/common/triangulation/inverse_depth.hpp>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace crvios::vins::init {

std::optional<Eigen::Vector3d> triangulate_track(uint64_t id, const std::vector<const FrameFeatures*>& frames,
                                                 const std::vector<std::optional<CameraFromC0>>& cameras,
                                                 double min_ray_angle_rad) {
  std::vector<common::BearingObservation> observations;
  std::vector<Eigen::Vector3d> rays_c0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (!cameras[k]) continue;
    const auto it = frames[k]->find(id);
    if (it == frames[k]->end()) continue;
    common::BearingObservation o;
    o.R_c_a = cameras[k]->R_c_c0;
    o.t_c_a = cameras[k]->t_c_c0;
    o.xy = it->second.n;
    observations.push_back(o);
    rays_c0.push_back((o.R_c_a.transpose() * o.xy.homogeneous()).normalized());
  }
  if (observations.size() < 2) return std::nullopt;
  // The widest pair of rays decides whether the depth is observable at all.
  double min_cos = 1.0;
  for (std::size_t a = 0; a < rays_c0.size(); ++a) {
    for (std::size_t b = a + 1; b < rays_c0.size(); ++b) min_cos = std::min(min_cos, rays_c0[a].dot(rays_c0[b]));
  }
  if (min_cos > std::cos(min_ray_angle_rad)) return std::nullopt;
  Eigen::Vector3d p_c0;
  if (!common::triangulate_linear(observations, &p_c0)) return std::nullopt;
  for (const common::BearingObservation& o : observations) {
    if (!((o.R_c_a * p_c0 + o.t_c_a).z() > 0.0)) return std::nullopt;
  }
  return p_c0;
}

std::optional<CameraFromC0> solve_pnp(const FrameFeatures& frame, std::size_t index,
                                      const std::map<uint64_t, Eigen::Vector3d>& p_c0, const CameraFromC0& guess,
                                      const InitOptions& options, std::string& reason) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const auto& [id, feature] : frame) {
    const auto it = p_c0.find(id);
    if (it == p_c0.end()) continue;
    object.emplace_back(it->second.x(), it->second.y(), it->second.z());
    image.emplace_back(feature.n.x(), feature.n.y());
  }
  std::ostringstream out;
  out << "sfm: pnp failed on frame " << index;
  if (static_cast<int>(object.size()) < std::max(options.min_pnp_points, 4)) {
    out << " (" << object.size() << " points)";
    reason = out.str();
    return std::nullopt;
  }
  cv::Mat R_cv, rvec, tvec;
  cv::eigen2cv(guess.R_c_c0, R_cv);
  cv::Rodrigues(R_cv, rvec);
  cv::eigen2cv(guess.t_c_c0, tvec);
  bool solved = false;
  try {
    solved = cv::solvePnP(object, image, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, true,
                          cv::SOLVEPNP_ITERATIVE);
    cv::Rodrigues(rvec, R_cv);
  } catch (const cv::Exception&) {
    solved = false;
  }
  CameraFromC0 camera;
  if (solved) {
    cv::cv2eigen(R_cv, camera.R_c_c0);
    cv::cv2eigen(tvec, camera.t_c_c0);
  }
  if (!solved || !camera.R_c_c0.allFinite() || !camera.t_c_c0.allFinite()) {
    reason = out.str();
    return std::nullopt;
  }
  // A mirrored or diverged solution puts the points behind the camera.
  int in_front = 0;
  for (const cv::Point3d& p : object) {
    in_front += (camera.R_c_c0 * Eigen::Vector3d(p.x, p.y, p.z) + camera.t_c_c0).z() > 0.0;
  }
  if (in_front < options.min_pnp_points) {
    out << " (" << in_front << " points in front)";
    reason = out.str();
    return std::nullopt;
  }
  return camera;
}

}  // namespace crvios::vins::init
