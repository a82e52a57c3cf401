#include "crvios/okvis/keypoints.hpp"

#include <crvios/common/triangulation/inverse_depth.hpp>
#include <crvios/core/geometry/so3.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <unordered_map>

namespace crvios::okvis {

namespace {

std::vector<Eigen::Vector2d> normalized(const ImageFeatures& f, const core::CameraModel& cam) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(f.keypoints.size());
  for (const Keypoint& k : f.keypoints) out.push_back(cam.pixel_to_normalized(k.uv));
  return out;
}

}  // namespace

std::vector<StereoMatch> match_stereo(const ImageFeatures& f0, const ImageFeatures& f1, const core::CameraModel& cam0,
                                      const core::CameraModel& cam1, const Eigen::Isometry3d& T_c1_c0,
                                      const StereoMatchOptions& options) {
  const std::vector<Eigen::Vector2d> x0 = normalized(f0, cam0), x1 = normalized(f1, cam1);
  const Eigen::Matrix3d R = T_c1_c0.linear();
  const Eigen::Vector3d t = T_c1_c0.translation();
  const Eigen::Matrix3d E = core::skew(t) * R;  // x1^T E x0 = 0
  const double band = options.max_epipolar_px / cam1.focal();
  const size_t n0 = f0.keypoints.size(), n1 = f1.keypoints.size();

  std::vector<int> best0(n0, -1), dist0(n0, INT_MAX), best1(n1, -1), dist1(n1, INT_MAX);
  for (size_t i = 0; i < n0; ++i) {
    if (f0.landmark[i] != 0) continue;
    const Eigen::Vector3d l = E * x0[i].homogeneous();
    const double norm = std::hypot(l.x(), l.y());
    if (!(norm > 0.0)) continue;
    const uint8_t* d0 = f0.descriptors.ptr<uint8_t>(static_cast<int>(i));
    for (size_t j = 0; j < n1; ++j) {
      if (f1.landmark[j] != 0) continue;
      if (std::abs(l.dot(x1[j].homogeneous())) > band * norm) continue;
      const int d = hamming(d0, f1.descriptors.ptr<uint8_t>(static_cast<int>(j)));
      if (d > options.max_hamming) continue;
      if (d < dist0[i]) dist0[i] = d, best0[i] = static_cast<int>(j);
      if (d < dist1[j]) dist1[j] = d, best1[j] = static_cast<int>(i);
    }
  }

  common::TriangulationOptions tri;
  tri.min_depth = options.min_depth;
  tri.max_depth = options.max_depth;
  tri.max_rms_error = options.max_epipolar_px / cam0.focal();
  tri.max_iterations = 5;
  std::vector<StereoMatch> out;
  for (size_t i = 0; i < n0; ++i) {
    const int j = best0[i];
    if (j < 0 || best1[static_cast<size_t>(j)] != static_cast<int>(i)) continue;
    std::vector<common::BearingObservation> obs(2);
    obs[0].xy = x0[i];
    obs[1].R_c_a = R;
    obs[1].t_c_a = t;
    obs[1].xy = x1[static_cast<size_t>(j)];
    const common::TriangulationResult r = common::triangulate_inverse_depth(obs, tri);
    if (!r.ok()) continue;
    out.push_back({static_cast<int>(i), j, r.p_a});
  }
  return out;
}

int match_by_projection(const std::vector<ProjectedLandmark>& landmarks, const ProjectionMatchOptions& options,
                        ImageFeatures& f) {
  // Keypoints bucketed in square cells of the search radius: a prediction's
  // candidates are in its cell and the eight around it.
  const double cell = std::max(1.0, options.radius_px);
  // Cells left of or above the image have negative indices: the key packs
  // their two's-complement bits (shifting a negative value is undefined).
  auto key = [](int cx, int cy) {
    return (static_cast<uint64_t>(static_cast<uint32_t>(cx)) << 32) | static_cast<uint32_t>(cy);
  };
  std::unordered_map<uint64_t, std::vector<int>> buckets;
  for (size_t k = 0; k < f.keypoints.size(); ++k) {
    if (f.landmark[k] != 0) continue;
    const Eigen::Vector2d& uv = f.keypoints[k].uv;
    buckets[key(static_cast<int>(std::floor(uv.x() / cell)), static_cast<int>(std::floor(uv.y() / cell)))].push_back(
        static_cast<int>(k));
  }
  std::vector<int> claim_dist(f.keypoints.size(), INT_MAX);
  std::vector<uint64_t> claim(f.keypoints.size(), 0);
  const double r2 = options.radius_px * options.radius_px;
  for (const ProjectedLandmark& lm : landmarks) {
    const int cx = static_cast<int>(std::floor(lm.uv.x() / cell)), cy = static_cast<int>(std::floor(lm.uv.y() / cell));
    int best = -1, best_d = options.max_hamming + 1;
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        const auto it = buckets.find(key(cx + dx, cy + dy));
        if (it == buckets.end()) continue;
        for (int k : it->second) {
          if ((f.keypoints[static_cast<size_t>(k)].uv - lm.uv).squaredNorm() > r2) continue;
          const uint8_t* d = f.descriptors.ptr<uint8_t>(k);
          for (const uint8_t* ld : lm.descriptors) {
            const int h = hamming(d, ld);
            if (h < best_d) best_d = h, best = k;
          }
        }
      }
    }
    if (best < 0 || best_d >= claim_dist[static_cast<size_t>(best)]) continue;
    claim_dist[static_cast<size_t>(best)] = best_d;
    claim[static_cast<size_t>(best)] = lm.id;
  }
  int matched = 0;
  for (size_t k = 0; k < f.keypoints.size(); ++k) {
    if (claim[k] == 0) continue;
    f.landmark[k] = claim[k];
    ++matched;
  }
  return matched;
}

}  // namespace crvios::okvis
