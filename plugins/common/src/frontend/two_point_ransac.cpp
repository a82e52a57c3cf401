#include "crvios/common/frontend/two_point_ransac.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace crvios::common {

namespace {

struct Match {
  Eigen::Vector3d f0;  // previous bearing on z = 1
  Eigen::Vector3d g;   // current bearing de-rotated into the previous frame, on z = 1
  Eigen::Vector3d c;   // f0 x g: the constraint row on t
  bool valid;
};

// First-order geometric (Sampson) distance of a match to the epipolar
// geometry E = [t]x, in normalized units.
double sampson(const Match& m, const Eigen::Vector3d& t) {
  const double e = t.dot(m.c);
  const Eigen::Vector3d l0 = t.cross(m.f0);
  const Eigen::Vector3d l1 = t.cross(m.g);
  const double den = l0.x() * l0.x() + l0.y() * l0.y() + l1.x() * l1.x() + l1.y() * l1.y();
  if (!(den > 1e-30)) return std::abs(e) > 1e-15 ? INFINITY : 0.0;
  return std::abs(e) / std::sqrt(den);
}

int count_inliers(const std::vector<Match>& m, const Eigen::Vector3d& t, double thr, std::vector<uint8_t>* mask) {
  int n = 0;
  for (size_t i = 0; i < m.size(); ++i) {
    const bool in = m[i].valid && sampson(m[i], t) < thr;
    if (mask) (*mask)[i] = in ? 1 : 0;
    n += in ? 1 : 0;
  }
  return n;
}

}  // namespace

TwoPointRansacResult two_point_ransac(const std::vector<Eigen::Vector2d>& n_prev,
                                      const std::vector<Eigen::Vector2d>& n_cur, const Eigen::Matrix3d& R_prev_cur,
                                      const TwoPointRansacOptions& options, std::mt19937& rng) {
  TwoPointRansacResult res;
  const size_t n = std::min(n_prev.size(), n_cur.size());
  res.inlier.assign(n, 1);
  res.inliers = static_cast<int>(n);
  if (n < 3) return res;

  std::vector<Match> m(n);
  std::vector<size_t> valid_idx;
  valid_idx.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    m[i].f0 = Eigen::Vector3d(n_prev[i].x(), n_prev[i].y(), 1.0);
    const Eigen::Vector3d g = R_prev_cur * Eigen::Vector3d(n_cur[i].x(), n_cur[i].y(), 1.0);
    // A bearing that rotates behind the previous camera cannot be a match.
    m[i].valid = g.z() > 1e-6 && m[i].f0.allFinite() && g.allFinite();
    m[i].g = m[i].valid ? Eigen::Vector3d(g / g.z()) : Eigen::Vector3d::Zero();
    m[i].c = m[i].f0.cross(m[i].g);
    if (m[i].valid) valid_idx.push_back(i);
  }
  const double thr = options.threshold;

  // Rotation-only model: the de-rotated points must coincide. It is the
  // right model when the camera barely translated, where every 2-point
  // hypothesis is built from noise and would let gross outliers through.
  std::vector<uint8_t> zero_mask(n, 0);
  int zero_inliers = 0;
  for (size_t i : valid_idx) {
    const bool in = (m[i].g - m[i].f0).head<2>().norm() < thr;
    zero_mask[i] = in ? 1 : 0;
    zero_inliers += in ? 1 : 0;
  }

  int best = -1;
  Eigen::Vector3d best_t = Eigen::Vector3d::Zero();
  if (valid_idx.size() >= 2) {
    std::uniform_int_distribution<size_t> pick_a(0, valid_idx.size() - 1);
    std::uniform_int_distribution<size_t> pick_b(0, valid_idx.size() - 2);
    int needed = options.max_iterations;
    int it = 0;
    for (; it < needed && it < options.max_iterations; ++it) {
      const size_t ia = pick_a(rng);
      size_t ib = pick_b(rng);
      if (ib >= ia) ++ib;  // two distinct matches
      const size_t a = valid_idx[ia], b = valid_idx[ib];
      Eigen::Vector3d t = m[a].c.cross(m[b].c);
      const double tn = t.norm();
      if (!(tn > 1e-12)) continue;
      t /= tn;
      const int k = count_inliers(m, t, thr, nullptr);
      if (k > best) {
        best = k;
        best_t = t;
        const double w = static_cast<double>(k) / static_cast<double>(n);
        const double p_fail = 1.0 - w * w;
        if (p_fail <= 1e-12) {
          needed = it + 1;
        } else {
          const double need = std::log(1.0 - options.confidence) / std::log(p_fail);
          needed = static_cast<int>(std::min<double>(options.max_iterations, std::ceil(need)));
        }
      }
    }
    res.iterations = it;
  }

  if (best >= 0) {
    // Least-squares t over the inliers (smallest eigenvector of sum c c^T),
    // kept if it explains at least as many matches.
    std::vector<uint8_t> mask(n, 0);
    count_inliers(m, best_t, thr, &mask);
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < n; ++i)
      if (mask[i]) A += m[i].c * m[i].c.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A);
    const Eigen::Vector3d t_ls = es.eigenvectors().col(0);
    const int k_ls = count_inliers(m, t_ls, thr, nullptr);
    if (k_ls >= best) {
      best = k_ls;
      best_t = t_ls;
    }
  }

  // Prefer the stricter rotation-only model unless translation explains
  // clearly more matches.
  if (best < 0 || zero_inliers >= 0.95 * best) {
    res.inlier = zero_mask;
    res.inliers = zero_inliers;
    res.t_dir.setZero();
    return res;
  }
  res.inliers = count_inliers(m, best_t, thr, &res.inlier);
  res.t_dir = best_t;
  return res;
}

}  // namespace crvios::common
