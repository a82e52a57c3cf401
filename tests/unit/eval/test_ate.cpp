#include <doctest/doctest.h>

#include "crvios/host/error.hpp"
#include "crvios/host/eval/ate.hpp"
#include "synthetic.hpp"

#include <cmath>

using namespace crvios::eval;
using namespace crvios::eval::testing;

namespace {

// The estimate as seen from another world frame: est = S^-1 (gt).
Trajectory in_other_frame(const Trajectory& gt, const SimilarityTransform& S) {
  SimilarityTransform inv;
  inv.s = 1.0 / S.s;
  inv.R = S.R.transpose();
  inv.t = -inv.s * (inv.R * S.t);
  return transform_trajectory(gt, inv);
}

Trajectory with_noise(const Trajectory& traj, double amplitude) {
  Trajectory out = traj;
  for (size_t k = 0; k < out.size(); ++k) {
    out[k].p += amplitude * Eigen::Vector3d(pseudo_noise(k, 0), pseudo_noise(k, 1), pseudo_noise(k, 2));
    out[k].q = out[k].q * Eigen::Quaterniond(Eigen::AngleAxisd(
                              0.02 * pseudo_noise(k, 3), Eigen::Vector3d(pseudo_noise(k, 4), 1, 0.5).normalized()));
  }
  return out;
}

const double kDeg = M_PI / 180.0;

}  // namespace

TEST_CASE("a rigidly moved estimate gives zero error with the matching alignment, not without") {
  const Trajectory gt = lissajous(300);
  const auto S_yaw = make_transform(1.0, rpy(0, 0, 40 * kDeg), {1.0, -2.0, 0.5});
  const auto S_se3 = make_transform(1.0, rpy(15 * kDeg, -10 * kDeg, 40 * kDeg), {1.0, -2.0, 0.5});
  const auto S_sim3 = make_transform(2.5, rpy(15 * kDeg, -10 * kDeg, 40 * kDeg), {1.0, -2.0, 0.5});

  const AteResult posyaw = compute_ate(gt, in_other_frame(gt, S_yaw), Alignment::PosYaw);
  CHECK(posyaw.matched == 300);
  CHECK(posyaw.trans_rmse_m < 1e-9);
  CHECK(posyaw.rot_rmse_deg < 1e-6);
  CHECK((posyaw.transform.R - S_yaw.R).norm() < 1e-9);
  CHECK((posyaw.transform.t - S_yaw.t).norm() < 1e-9);

  const AteResult se3 = compute_ate(gt, in_other_frame(gt, S_se3), Alignment::SE3);
  CHECK(se3.trans_rmse_m < 1e-9);
  CHECK(se3.rot_rmse_deg < 1e-6);
  CHECK(se3.scale == 1.0);

  const AteResult sim3 = compute_ate(gt, in_other_frame(gt, S_sim3), Alignment::Sim3);
  CHECK(sim3.trans_rmse_m < 1e-9);
  CHECK(sim3.rot_rmse_deg < 1e-6);
  CHECK(sim3.scale == doctest::Approx(2.5).epsilon(1e-9));

  // The same estimates with too few degrees of freedom keep an error.
  CHECK(compute_ate(gt, in_other_frame(gt, S_yaw), Alignment::None).trans_rmse_m > 0.5);
  CHECK(compute_ate(gt, in_other_frame(gt, S_se3), Alignment::PosYaw).trans_rmse_m > 0.05);
  CHECK(compute_ate(gt, in_other_frame(gt, S_se3), Alignment::PosYaw).rot_rmse_deg > 5.0);
  CHECK(compute_ate(gt, in_other_frame(gt, S_sim3), Alignment::SE3).trans_rmse_m > 0.3);
  // A rotation alone: the rotation ATE without alignment is its angle.
  const auto S_rot = make_transform(1.0, rpy(0, 0, 30 * kDeg), Eigen::Vector3d::Zero());
  CHECK(compute_ate(gt, in_other_frame(gt, S_rot), Alignment::None).rot_rmse_deg == doctest::Approx(30.0));
}

TEST_CASE("a constant 5 cm offset gives 0.05 m without alignment, 0 with") {
  const Trajectory gt = lissajous(200);
  Trajectory est = gt;
  for (auto& p : est) p.p.y() += 0.05;
  const AteResult none = compute_ate(gt, est, Alignment::None);
  CHECK(none.trans_rmse_m == doctest::Approx(0.05).epsilon(1e-9));
  CHECK(none.trans_mean_m == doctest::Approx(0.05).epsilon(1e-9));
  CHECK(none.trans_max_m == doctest::Approx(0.05).epsilon(1e-9));
  CHECK(none.rot_rmse_deg < 1e-6);
  CHECK(compute_ate(gt, est, Alignment::PosYaw).trans_rmse_m < 1e-9);
  CHECK(compute_ate(gt, est, Alignment::SE3).trans_rmse_m < 1e-9);
}

TEST_CASE("known noise gives the expected RMSE") {
  const Trajectory gt = lissajous(400);
  // +-3 cm alternating along x: zero-mean and uncorrelated with the path, so
  // alignment cannot remove it; without alignment the RMSE is exactly 3 cm.
  Trajectory est = gt;
  for (size_t k = 0; k < est.size(); ++k) est[k].p.x() += (k % 2 ? 0.03 : -0.03);
  CHECK(compute_ate(gt, est, Alignment::None).trans_rmse_m == doctest::Approx(0.03).epsilon(1e-9));
  const double se3 = compute_ate(gt, est, Alignment::SE3).trans_rmse_m;
  CHECK(se3 <= 0.03 + 1e-12);
  CHECK(se3 > 0.0299);

  // A constant body-frame rotation error of 3 deg: rotation ATE 3 deg, no translation error.
  Trajectory rot = gt;
  for (auto& p : rot) p.q = p.q * Eigen::Quaterniond(Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d(1, 2, 3).normalized()));
  const AteResult r = compute_ate(gt, rot, Alignment::None);
  CHECK(r.rot_rmse_deg == doctest::Approx(3.0).epsilon(1e-9));
  CHECK(r.rot_median_deg == doctest::Approx(3.0).epsilon(1e-9));
  CHECK(r.trans_rmse_m < 1e-12);

  // Per-pose errors: RMSE is sqrt(mean(e^2)) of the reported per-pose errors.
  const AteResult n = compute_ate(gt, with_noise(gt, 0.02), Alignment::None);
  double sum_sq = 0;
  for (size_t k = 0; k < gt.size(); ++k) {
    const Eigen::Vector3d expected(pseudo_noise(k, 0), pseudo_noise(k, 1), pseudo_noise(k, 2));
    CHECK(n.trans_err_m[k] == doctest::Approx(0.02 * expected.norm()).epsilon(1e-9));
    sum_sq += std::pow(0.02 * expected.norm(), 2);
  }
  CHECK(n.trans_rmse_m == doctest::Approx(std::sqrt(sum_sq / static_cast<double>(gt.size()))).epsilon(1e-12));
}

TEST_CASE("alignment invariance") {
  const Trajectory gt = lissajous(300);
  const Trajectory est = with_noise(gt, 0.03);
  const AteResult se3_ref = compute_ate(gt, est, Alignment::SE3);
  const AteResult yaw_ref = compute_ate(gt, est, Alignment::PosYaw);
  const AteResult sim_ref = compute_ate(gt, est, Alignment::Sim3);
  REQUIRE(se3_ref.trans_rmse_m > 0.01);

  // Any SE3 applied to the estimate leaves se3 unchanged; a yaw+translation leaves posyaw unchanged.
  const auto any = make_transform(1.0, rpy(0.4, -0.7, 2.0), {3.0, 1.0, -4.0});
  const AteResult se3_moved = compute_ate(gt, transform_trajectory(est, any), Alignment::SE3);
  CHECK(se3_moved.trans_rmse_m == doctest::Approx(se3_ref.trans_rmse_m).epsilon(1e-9));
  CHECK(se3_moved.rot_rmse_deg == doctest::Approx(se3_ref.rot_rmse_deg).epsilon(1e-9));

  const auto yaw = make_transform(1.0, rpy(0, 0, -2.5), {-1.0, 7.0, 0.3});
  const AteResult yaw_moved = compute_ate(gt, transform_trajectory(est, yaw), Alignment::PosYaw);
  CHECK(yaw_moved.trans_rmse_m == doctest::Approx(yaw_ref.trans_rmse_m).epsilon(1e-9));
  CHECK(yaw_moved.rot_rmse_deg == doctest::Approx(yaw_ref.rot_rmse_deg).epsilon(1e-9));
  const AteResult se3_yaw_moved = compute_ate(gt, transform_trajectory(est, yaw), Alignment::SE3);
  CHECK(se3_yaw_moved.trans_rmse_m == doctest::Approx(se3_ref.trans_rmse_m).epsilon(1e-9));

  // A roll breaks posyaw but not se3.
  const auto roll = make_transform(1.0, rpy(10 * kDeg, 0, 0), Eigen::Vector3d::Zero());
  const Trajectory rolled = transform_trajectory(est, roll);
  CHECK(compute_ate(gt, rolled, Alignment::SE3).trans_rmse_m == doctest::Approx(se3_ref.trans_rmse_m).epsilon(1e-9));
  CHECK(compute_ate(gt, rolled, Alignment::PosYaw).trans_rmse_m > yaw_ref.trans_rmse_m + 0.02);
  CHECK(compute_ate(gt, rolled, Alignment::PosYaw).rot_rmse_deg > 5.0);

  // A similarity leaves sim3 unchanged (errors are measured in the gt frame).
  const auto sim = make_transform(0.4, rpy(0.4, -0.7, 2.0), {3.0, 1.0, -4.0});
  const AteResult sim_moved = compute_ate(gt, transform_trajectory(est, sim), Alignment::Sim3);
  CHECK(sim_moved.trans_rmse_m == doctest::Approx(sim_ref.trans_rmse_m).epsilon(1e-9));
  CHECK(sim_moved.scale == doctest::Approx(sim_ref.scale / 0.4).epsilon(1e-9));

  // More freedom never fits worse.
  CHECK(sim_ref.trans_rmse_m <= se3_ref.trans_rmse_m + 1e-12);
  CHECK(se3_ref.trans_rmse_m <= yaw_ref.trans_rmse_m + 1e-12);
}

TEST_CASE("posyaw closed form is the least-squares yaw") {
  const Trajectory gt = lissajous(250);
  const Trajectory est = with_noise(in_other_frame(gt, make_transform(1.0, rpy(0.05, -0.03, 1.2), {0.3, 0.2, 0.1})), 0.05);
  const AteResult best = compute_ate(gt, est, Alignment::PosYaw);
  // Perturbing the found yaw either way (translation re-fitted) increases the RMSE.
  std::vector<Eigen::Vector3d> pg, pe;
  for (const auto& m : best.matches) {
    pg.push_back(gt[m.gt].p);
    pe.push_back(est[m.est].p);
  }
  const double yaw = std::atan2(best.transform.R(1, 0), best.transform.R(0, 0));
  for (double d : {-1e-3, 1e-3}) {
    SimilarityTransform S;
    S.R = rpy(0, 0, yaw + d);
    Eigen::Vector3d mg = Eigen::Vector3d::Zero(), me = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < pg.size(); ++k) {
      mg += pg[k];
      me += pe[k];
    }
    S.t = (mg - S.R * me) / static_cast<double>(pg.size());
    double sq = 0;
    for (size_t k = 0; k < pg.size(); ++k) sq += (pg[k] - S.apply(pe[k])).squaredNorm();
    CHECK(std::sqrt(sq / static_cast<double>(pg.size())) > best.trans_rmse_m);
  }
}

TEST_CASE("association: nearest within the tolerance, each pose once") {
  Trajectory gt = lissajous(100);  // 10 Hz
  Trajectory est;
  for (size_t k = 0; k < gt.size(); k += 2) {
    StampedPose p = gt[k];
    p.t_ns += 7000000;  // 7 ms late
    est.push_back(p);
  }
  StampedPose late = gt.back();
  late.t_ns += 500000000;  // beyond the ground truth
  est.push_back(late);
  auto m = associate(gt, est, 0.02);
  REQUIRE(m.size() == 50);
  CHECK(m[3].est == 3);
  CHECK(m[3].gt == 6);
  CHECK(associate(gt, est, 0.007).empty());  // |dt| < max_dt, strictly
  CHECK(associate(gt, est, 0.0071).size() == 50);

  // Two estimates at the same time take the two nearest ground-truth poses.
  Trajectory dup = {gt[10], gt[10]};
  dup[0].t_ns = dup[1].t_ns = gt[10].t_ns + 40000000;  // 40 ms after gt[10], 60 ms before gt[11]
  m = associate(gt, dup, 0.07);
  REQUIRE(m.size() == 2);
  CHECK(m[0].gt == 10);
  CHECK(m[1].gt == 11);

  CHECK_THROWS_AS(compute_ate(gt, {late}, Alignment::SE3), crvios::InputError);
  CHECK_THROWS_AS(associate(gt, est, -1.0), crvios::InputError);
}

TEST_CASE("too few or degenerate poses are refused") {
  const Trajectory gt = lissajous(10);
  const Trajectory two(gt.begin(), gt.begin() + 2);
  CHECK_THROWS_AS(compute_ate(gt, two, Alignment::SE3), crvios::InputError);
  CHECK_NOTHROW(compute_ate(gt, two, Alignment::PosYaw));
  Trajectory still = gt;
  for (auto& p : still) p.p = Eigen::Vector3d(1, 2, 3);
  CHECK_THROWS_AS(compute_ate(gt, still, Alignment::Sim3), crvios::InputError);
  CHECK_THROWS_AS(parse_alignment("SE3"), crvios::InputError);
  CHECK(parse_alignment("posyaw") == Alignment::PosYaw);
}

TEST_CASE("error statistics follow numpy (median of an even count, population std)") {
  const ErrorStats s = error_stats({4.0, 1.0, 3.0, 2.0});
  CHECK(s.median == doctest::Approx(2.5));
  CHECK(s.mean == doctest::Approx(2.5));
  CHECK(s.rmse == doctest::Approx(std::sqrt(7.5)));
  CHECK(s.std == doctest::Approx(std::sqrt(1.25)));
  CHECK(s.min == 1.0);
  CHECK(s.max == 4.0);
  CHECK(error_stats({}).count == 0);
}
