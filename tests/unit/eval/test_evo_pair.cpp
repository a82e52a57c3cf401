// The public evo test pair (V1_02_medium ground truth and a VIO estimate of
// it). Reference numbers from tests/unit/eval/reference_eval.py, an
// independent numpy implementation (SVD Umeyama and Horn's quaternion method,
// posyaw by a yaw scan, relative error with 4x4 matrices), run at development
// time:
//   rpg association on exact ns times (closest first, unique, < 0.02 s):
//     798 matched; se3 0.0917309 m / 2.716670 deg; posyaw 0.0918465 m /
//     2.723926 deg; sim3 0.0838455 m, scale 0.979698;
//     RE 10 % (7.58 m): 690 sub-trajectories, trans % rmse 1.668700, median
//     1.454612, deg/m rmse 0.270903; RE 50 % (37.94 m): 461, 0.376505 %.
//   The same rule on float seconds (as rpg's python runs it): se3 0.0917341 m.
//   evo's association (nearest, <= 0.01 s, float seconds): se3 0.0917271 m.
// The three differ only in which gt pose the 4 repeated estimate stamps get
// (two candidates almost exactly 5 ms either side): < 0.01 mm.
#include <doctest/doctest.h>

#include "crvios/host/eval/ate.hpp"
#include "crvios/host/eval/relative_error.hpp"

#include <filesystem>

using namespace crvios::eval;

namespace {

const std::string kDir = std::string(CRVIOS_SHARED_DATA_DIR) + "/euroc";
const std::string kGt = kDir + "/groundtruth/V1_02_medium.csv";
const std::string kEst = kDir + "/trajectories/V1_02_estimate_evo.tum";

bool have_pair() {
  if (std::filesystem::exists(kGt) && std::filesystem::exists(kEst)) return true;
  MESSAGE("SKIPPED: evo test pair not found under " << kDir);
  return false;
}

Trajectory read_est() {
  ReadOptions options;
  options.allow_equal_times = true;
  ReadReport report;
  Trajectory est = read_trajectory(kEst, options, &report);
  CHECK(report.equal_times == 4);  // the file repeats 4 timestamps
  return est;
}

}  // namespace

TEST_CASE("evo pair: ATE agrees with the independent numpy reference to 1 mm") {
  if (!have_pair()) return;
  const Trajectory gt = read_trajectory(kGt);
  const Trajectory est = read_est();
  CHECK(est.size() == 807);

  const AteResult se3 = compute_ate(gt, est, Alignment::SE3);
  MESSAGE("se3 ATE " << se3.trans_rmse_m << " m, " << se3.rot_rmse_deg << " deg, matched " << se3.matched);
  CHECK(se3.matched == 798);
  CHECK(std::abs(se3.trans_rmse_m - 0.0917309) < 1e-3);  // the requirement: 1 mm
  CHECK(std::abs(se3.trans_rmse_m - 0.0917309) < 1e-6);  // same definition, same digits
  CHECK(std::abs(se3.rot_rmse_deg - 2.716670) < 1e-4);

  const AteResult posyaw = compute_ate(gt, est, Alignment::PosYaw);
  MESSAGE("posyaw ATE " << posyaw.trans_rmse_m << " m, " << posyaw.rot_rmse_deg << " deg");
  CHECK(std::abs(posyaw.trans_rmse_m - 0.0918465) < 1e-3);
  CHECK(std::abs(posyaw.trans_rmse_m - 0.0918465) < 1e-6);
  CHECK(std::abs(posyaw.rot_rmse_deg - 2.723926) < 1e-4);

  const AteResult sim3 = compute_ate(gt, est, Alignment::Sim3);
  CHECK(std::abs(sim3.trans_rmse_m - 0.0838455) < 1e-6);
  CHECK(std::abs(sim3.scale - 0.979698) < 1e-5);

  // evo's default tolerance (0.01 s) matches the same poses; evo lets the
  // repeated stamps share a gt pose, which moves its number by < 0.01 mm.
  const AteResult evo_tol = compute_ate(gt, est, Alignment::SE3, 0.01);
  CHECK(evo_tol.matched == 798);
  CHECK(std::abs(evo_tol.trans_rmse_m - 0.0917271) < 1e-3);
}

TEST_CASE("evo pair: relative error agrees with the numpy reference") {
  if (!have_pair()) return;
  const Trajectory gt = read_trajectory(kGt);
  const Trajectory est = read_est();
  const auto re = compute_relative_error(gt, est);
  REQUIRE(re.size() == 5);
  CHECK(re[0].length_m == doctest::Approx(7.58));
  CHECK(re[0].count == 690);
  CHECK(std::abs(re[0].trans_pct.rmse - 1.668700) < 1e-5);
  CHECK(std::abs(re[0].trans_pct.median - 1.454612) < 1e-5);
  CHECK(std::abs(re[0].rot_deg_per_m.rmse - 0.270903) < 1e-5);
  CHECK(re[4].length_m == doctest::Approx(37.94));
  CHECK(re[4].count == 461);
  CHECK(std::abs(re[4].trans_pct.rmse - 0.376505) < 1e-5);
}
