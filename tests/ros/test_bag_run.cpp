// `crvios run` on a bag written from a short rendered sequence gives the
// trajectory of the same run on the ASL folder, line for line (the offline
// player is deterministic and the bag carries the same pixels, stamps and
// IMU doubles); the bag's ground truth topic gives the same ATE.
#include <crvios/test_support/runs.hpp>
#include <crvios/test_support/sequences.hpp>

#include <doctest/doctest.h>

#include "crvios/ros/bag.hpp"
#include "fixture.hpp"

#include <filesystem>

namespace fs = std::filesystem;
namespace t = crvios::test;

TEST_CASE("msckf on the bag written from an ASL folder gives the ASL folder's trajectory") {
  crvios::bag::register_bag_reader();
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "bag_run";
  const fs::path data = dir / "data";
  // 2 s at rest for the static initializer, then 2 s of motion.
  const crvios::sim::SimResult sim = crvios::test_support::render_preset(data, crvios::sim::Preset::Medium, 4.0, 7);
  REQUIRE(sim.frames > 70);
  const fs::path bag = dir / "seq.bag";
  const crvios::bag::WriteStats written = crvios::bag::write_bag_from_asl(data.string(), bag.string(), {});
  CHECK(written.frames == static_cast<size_t>(sim.frames));
  CHECK(written.groundtruth_poses > 0);

  crvios::run::RunOptions options;
  options.dataset = data;
  options.out_dir = dir / "run_asl";
  const crvios::run::RunResult by_asl = crvios::test_support::run_profile_text(crvios::test_support::kMsckfProfile, options);
  options.dataset = bag;
  options.out_dir = dir / "run_bag";
  options.calibration_dir = data;
  const crvios::run::RunResult by_bag = crvios::test_support::run_profile_text(crvios::test_support::kMsckfProfile, options);

  const auto reference = t::read_lines((by_asl.out_dir / "trajectory.tum").string());
  MESSAGE("ASL run: " << reference.size() << " poses, ATE " << by_asl.summary["ate_trans_rmse_m"] << " m; bag run ATE "
                      << by_bag.summary["ate_trans_rmse_m"] << " m");
  REQUIRE(reference.size() > 40);
  CHECK(t::read_lines((by_bag.out_dir / "trajectory.tum").string()) == reference);
  CHECK(by_bag.summary["frames_total"] == by_asl.summary["frames_total"]);
  CHECK(by_bag.summary["imu_samples"] == by_asl.summary["imu_samples"]);
  REQUIRE(by_bag.summary.contains("ate_trans_rmse_m"));
  CHECK(by_bag.summary["ate_trans_rmse_m"].get<double>() ==
        doctest::Approx(by_asl.summary["ate_trans_rmse_m"].get<double>()).epsilon(1e-6));
  CHECK(by_bag.summary["calibration"]["folder"] == data.string());
}
