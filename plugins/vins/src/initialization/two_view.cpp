// The reference pair of the SfM: frame l and the newest frame, related by
// an essential matrix (VINS-Mono's relativePose / solveRelativeRT).
#include "sfm.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <cmath>
#include <sstream>

namespace crvios::vins::init {

double average_parallax(const FrameFeatures& a, const FrameFeatures& b, std::size_t* common) {
  double sum = 0.0;
  std::size_t count = 0;
  for (const auto& [id, feature] : a) {
    const auto it = b.find(id);
    if (it == b.end()) continue;
    sum += (feature.n - it->second.n).norm();
    ++count;
  }
  if (common) *common = count;
  return count ? sum / static_cast<double>(count) : 0.0;
}

namespace {

// Five-point RANSAC on the common features of l and n, then the cheirality
// test of recoverPose; the two point lists are in the same order.
std::optional<ReferencePair> relative_pose(const FrameFeatures& l, const FrameFeatures& n, const InitOptions& options,
                                           int* inliers) {
  std::vector<cv::Point2d> points_l, points_n;
  for (const auto& [id, feature] : l) {
    const auto it = n.find(id);
    if (it == n.end()) continue;
    points_l.emplace_back(feature.n.x(), feature.n.y());
    points_n.emplace_back(it->second.n.x(), it->second.n.y());
  }
  *inliers = 0;
  if (points_l.size() < 5) return std::nullopt;  // the five-point solver's minimum
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat mask, R_cv, t_cv;
  try {
    const cv::Mat E = cv::findEssentialMat(points_l, points_n, K, cv::RANSAC, 0.99, options.essential_threshold, 1000, mask);
    // Degenerate samples can leave several stacked solutions or none.
    if (E.rows != 3 || E.cols != 3) return std::nullopt;
    *inliers = cv::recoverPose(E, points_l, points_n, K, R_cv, t_cv, mask);
  } catch (const cv::Exception&) {
    return std::nullopt;  // bad data (e.g. all points identical) must not throw
  }
  if (*inliers < options.min_essential_inliers) return std::nullopt;
  ReferencePair pair;
  cv::cv2eigen(R_cv, pair.R_cn_cl);
  cv::cv2eigen(t_cv, pair.t_cn_cl);
  if (!pair.R_cn_cl.allFinite() || !pair.t_cn_cl.allFinite() || pair.t_cn_cl.norm() < 0.5) return std::nullopt;
  pair.t_cn_cl.normalize();
  return pair;
}

}  // namespace

std::optional<ReferencePair> find_reference_pair(const std::vector<const FrameFeatures*>& frames,
                                                 const InitOptions& options, std::string& reason) {
  const std::size_t newest = frames.size() - 1;
  // The most promising failure is reported: the stage the best candidate reached.
  std::size_t best_common = 0;
  double best_parallax = 0.0;
  int best_inliers = -1;
  for (std::size_t l = 0; l < newest; ++l) {
    std::size_t common = 0;
    const double parallax = average_parallax(*frames[l], *frames[newest], &common);
    best_common = std::max(best_common, common);
    if (static_cast<int>(common) < options.min_correspondences) continue;
    best_parallax = std::max(best_parallax, parallax);
    if (parallax < options.min_parallax) continue;
    int inliers = 0;
    std::optional<ReferencePair> pair = relative_pose(*frames[l], *frames[newest], options, &inliers);
    if (pair) {
      pair->reference = l;
      return pair;
    }
    best_inliers = std::max(best_inliers, inliers);
  }
  std::ostringstream out;
  if (static_cast<int>(best_common) < options.min_correspondences) {
    out << "sfm: not enough correspondences with the newest frame (" << best_common << ")";
  } else if (best_inliers < 0) {
    out << "sfm: not enough parallax (" << best_parallax << " normalized)";
  } else {
    out << "sfm: essential matrix failed (" << best_inliers << " inliers)";
  }
  reason = out.str();
  return std::nullopt;
}

}  // namespace crvios::vins::init
