// Two-point RANSAC on synthetic 3D scenes with known motion.
#include <doctest/doctest.h>

#include <crvios/common/frontend/two_point_ransac.hpp>

#include <Eigen/Geometry>
#include <random>
#include <crvios/test_support/draws.hpp>

using namespace crvios::common;

namespace {

struct Scene {
  std::vector<Eigen::Vector2d> n_prev, n_cur;
  std::vector<bool> outlier;
};

// Points in front of the previous camera; the current camera at p_prev_cur
// with orientation R_prev_cur. Pixel noise sigma in normalized units.
Scene make_scene(const Eigen::Matrix3d& R_prev_cur, const Eigen::Vector3d& p_prev_cur, int n, double outlier_ratio,
                 double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-0.6, 0.6), uy(-0.4, 0.4), uz(1.5, 8.0), u01(0, 1), off(-0.08, 0.08);
  std::normal_distribution<double> noise(0.0, sigma);
  Scene s;
  while (static_cast<int>(s.n_prev.size()) < n) {
    const double z = uz(rng);
    const double y = uy(rng), x = ux(rng);  // one order under every compiler
    const Eigen::Vector3d P(x * z, y * z, z);
    const Eigen::Vector3d Pc = R_prev_cur.transpose() * (P - p_prev_cur);
    if (Pc.z() < 0.5) continue;
    Eigen::Vector2d a = P.head<2>() / P.z() + crvios::test_support::draw2(noise, rng);
    Eigen::Vector2d b = Pc.head<2>() / Pc.z() + crvios::test_support::draw2(noise, rng);
    const bool out = u01(rng) < outlier_ratio;
    if (out) b += crvios::test_support::draw2(off, rng) + Eigen::Vector2d(0.03, 0.03);  // >= ~15 px off
    s.n_prev.push_back(a);
    s.n_cur.push_back(b);
    s.outlier.push_back(out);
  }
  return s;
}

}  // namespace

TEST_CASE("two-point RANSAC separates planted outliers under rotation and translation") {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.08, Eigen::Vector3d(0.2, 1.0, -0.3).normalized())).toRotationMatrix();
  const Eigen::Vector3d t(0.25, -0.05, 0.1);
  const Scene s = make_scene(R, t, 200, 0.2, 0.5 / 450.0, 7);
  std::mt19937 rng(1);
  TwoPointRansacOptions o;
  o.threshold = 2.0 / 450.0;
  const TwoPointRansacResult r = two_point_ransac(s.n_prev, s.n_cur, R, o, rng);
  int kept_out = 0, lost_in = 0, outliers = 0;
  for (size_t i = 0; i < s.outlier.size(); ++i) {
    outliers += s.outlier[i] ? 1 : 0;
    if (s.outlier[i] && r.inlier[i]) ++kept_out;
    if (!s.outlier[i] && !r.inlier[i]) ++lost_in;
  }
  MESSAGE("outliers ", outliers, ": kept ", kept_out, "; inliers lost ", lost_in, "; iterations ", r.iterations);
  CHECK(outliers > 20);
  CHECK(kept_out <= outliers / 10);  // an offset nearly along an epipolar line can pass
  CHECK(lost_in <= 4);
  // The translation direction is recovered (up to sign).
  CHECK(std::abs(r.t_dir.dot(t.normalized())) > 0.99);
}

TEST_CASE("two-point RANSAC with pure rotation uses the rotation-only model") {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Scene s = make_scene(R, Eigen::Vector3d::Zero(), 150, 0.1, 0.3 / 450.0, 3);
  std::mt19937 rng(2);
  TwoPointRansacOptions o;
  o.threshold = 2.0 / 450.0;
  const TwoPointRansacResult r = two_point_ransac(s.n_prev, s.n_cur, R, o, rng);
  int kept_out = 0, lost_in = 0;
  for (size_t i = 0; i < s.outlier.size(); ++i) {
    if (s.outlier[i] && r.inlier[i]) ++kept_out;
    if (!s.outlier[i] && !r.inlier[i]) ++lost_in;
  }
  CHECK(r.t_dir.norm() == 0.0);
  CHECK(kept_out == 0);
  CHECK(lost_in == 0);
}

TEST_CASE("two-point RANSAC: a wrong rotation makes the matches inconsistent") {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Scene s = make_scene(R, Eigen::Vector3d(0.1, 0, 0), 150, 0.0, 0.0, 5);
  std::mt19937 rng(3);
  TwoPointRansacOptions o;
  o.threshold = 1.0 / 450.0;
  CHECK(two_point_ransac(s.n_prev, s.n_cur, R, o, rng).inliers == 150);
  // Ignoring a 5.7 degree roll leaves no single translation explaining all.
  CHECK(two_point_ransac(s.n_prev, s.n_cur, Eigen::Matrix3d::Identity(), o, rng).inliers < 120);
}

TEST_CASE("two-point RANSAC keeps everything when there is nothing to vote on") {
  std::mt19937 rng(4);
  const std::vector<Eigen::Vector2d> a = {{0, 0}, {0.1, 0.1}}, b = {{0.5, 0}, {0.1, -0.3}};
  const TwoPointRansacResult r = two_point_ransac(a, b, Eigen::Matrix3d::Identity(), {}, rng);
  CHECK(r.inliers == 2);
  CHECK(two_point_ransac({}, {}, Eigen::Matrix3d::Identity(), {}, rng).inlier.empty());
}
