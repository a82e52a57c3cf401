#include <doctest/doctest.h>

#include "crvios/host/eval/relative_error.hpp"
#include "synthetic.hpp"

#include <cmath>

using namespace crvios::eval;
using namespace crvios::eval::testing;

TEST_CASE("relative error is zero for a rigidly moved estimate, whatever the alignment") {
  const Trajectory gt = lissajous(400);
  const Trajectory est = transform_trajectory(gt, make_transform(1.0, rpy(0.3, -0.2, 1.0), {4.0, -1.0, 2.0}));
  for (Alignment a : {Alignment::PosYaw, Alignment::SE3, Alignment::None}) {
    const auto re = compute_relative_error(gt, est, default_re_fractions(), a);
    REQUIRE(re.size() == 5);
    for (const auto& r : re) {
      CHECK(r.count > 10);
      CHECK(r.trans_pct.max < 1e-9);
      CHECK(r.rot_deg_per_m.max < 1e-5);
    }
  }
}

TEST_CASE("sub-trajectory selection and count follow rpg (closest end within 20 % of the length)") {
  // 201 poses 0.1 m apart: 20 m. L = 5.05 m: ends 50 or 51 steps ahead; a
  // start qualifies while 20 - d_i > 5.05 - 1.01, i.e. i <= 159.
  const Trajectory gt = straight_line(201, 0.1);
  const auto re = compute_relative_error_lengths(gt, gt, {5.05});
  REQUIRE(re.size() == 1);
  CHECK(re[0].count == 160);
  CHECK(re[0].length_m == 5.05);
  // Lengths from fractions are truncated to cm: 0.1234 * 20 m = 2.468 -> 2.46.
  const auto fr = compute_relative_error(gt, gt, {0.1234, 0.5});
  CHECK(fr[0].length_m == doctest::Approx(2.46));
  CHECK(fr[0].fraction == 0.1234);
  CHECK(fr[1].length_m == doctest::Approx(10.0));
  // Too long for two sub-trajectories: no statistics.
  CHECK(compute_relative_error_lengths(gt, gt, {30.0})[0].count == 0);
}

TEST_CASE("a scale error shows as translation %, removed by sim3's scale") {
  // Estimate 2 % too long on a straight line: every relative translation is
  // 2 % too long, so the relative error is 2 % of the true relative distance.
  const Trajectory gt = straight_line(301, 0.05);
  Trajectory est = gt;
  for (auto& p : est) p.p *= 1.02;
  const auto re = compute_relative_error_lengths(gt, est, {2.0, 5.0}, Alignment::PosYaw);
  for (const auto& r : re) {
    REQUIRE(r.count > 0);
    // ||t_E|| = 0.02 * (d_j - d_i), d_j - d_i within one step of L.
    CHECK(r.trans_pct.median == doctest::Approx(2.0).epsilon(0.05 / r.length_m + 1e-9));
    CHECK(r.trans_m.max <= 0.02 * (r.length_m + 0.05) + 1e-9);
    CHECK(r.rot_deg_per_m.max < 1e-6);
  }
  const auto sim = compute_relative_error_lengths(gt, est, {2.0, 5.0}, Alignment::Sim3);
  for (const auto& r : sim) CHECK(r.trans_pct.max < 1e-6);
}

TEST_CASE("a yaw drift proportional to distance shows as deg/m") {
  // R_est_k = Rz(rate * d_k) R_gt_k: the relative rotation error over a
  // sub-trajectory is rate * (d_j - d_i).
  const Trajectory gt = straight_line(401, 0.05);
  const double rate_deg_per_m = 0.5;
  Trajectory est = gt;
  for (size_t k = 0; k < est.size(); ++k) {
    const double d = 0.05 * static_cast<double>(k);
    est[k].q = Eigen::Quaterniond(Eigen::AngleAxisd(rate_deg_per_m * d * M_PI / 180.0, Eigen::Vector3d::UnitZ())) * gt[k].q;
  }
  const auto re = compute_relative_error_lengths(gt, est, {4.0, 8.0});
  for (const auto& r : re) {
    REQUIRE(r.count > 0);
    CHECK(r.rot_deg_per_m.median == doctest::Approx(rate_deg_per_m).epsilon(0.05 / r.length_m + 1e-9));
    CHECK(r.rot_deg.median == doctest::Approx(rate_deg_per_m * r.length_m).epsilon(0.05 / r.length_m + 1e-9));
    CHECK(r.yaw_deg.median == doctest::Approx(rate_deg_per_m * r.length_m).epsilon(0.05 / r.length_m + 1e-9));
  }
}

TEST_CASE("path_length sums position steps") {
  CHECK(path_length(straight_line(11, 0.3)) == doctest::Approx(3.0));
  CHECK(path_length({}) == 0.0);
}
