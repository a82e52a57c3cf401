// `crvios run --calib camchain-imucam.yaml --imu imu.yaml` end to end: msckf
// on a short rendered sequence gives the same trajectory with Kalibr files
// written from the sequence's sensor.yaml as with the sensor.yaml files, and
// camera stamps late by a known offset, corrected by timeshift_cam_imu, give
// that trajectory too (the offline player is deterministic).
#include <crvios/test_support/runs.hpp>
#include <crvios/test_support/sequences.hpp>

#include <doctest/doctest.h>

#include "fixture.hpp"
#include "kalibr_fixture.hpp"

#include <filesystem>

namespace fs = std::filesystem;
namespace t = crvios::test;

namespace {

crvios::run::RunResult run(const fs::path& data, const fs::path& out, const t::KalibrFiles* kalibr) {
  crvios::run::RunOptions options;
  options.dataset = data;
  options.out_dir = out;
  if (kalibr != nullptr) {
    options.kalibr_camchain = kalibr->camchain;
    options.kalibr_imu = kalibr->imu;
  }
  return crvios::test_support::run_profile_text(crvios::test_support::kMsckfProfile, options);
}

/// A copy of `from` whose camera data.csv stamps are `late_ns` late (images
/// shared through links, IMU and ground truth copied), with no camera
/// sensor.yaml: only Kalibr files can calibrate it.
void write_late_copy(const fs::path& from, const fs::path& to, int64_t late_ns) {
  fs::remove_all(to);
  fs::create_directories(to / "mav0");
  for (const char* cam : {"cam0", "cam1"}) {
    fs::create_directories(to / "mav0" / cam);
    fs::create_directory_symlink(fs::absolute(from / "mav0" / cam / "data"), to / "mav0" / cam / "data");
    auto rows = t::read_lines((from / "mav0" / cam / "data.csv").string());
    for (size_t k = 1; k < rows.size(); ++k) {
      const size_t comma = rows[k].find(',');
      rows[k] = std::to_string(std::stoll(rows[k].substr(0, comma)) + late_ns) + rows[k].substr(comma);
    }
    t::write_lines((to / "mav0" / cam / "data.csv").string(), rows);
  }
  for (const char* dir : {"imu0", "state_groundtruth_estimate0"})
    fs::copy(from / "mav0" / dir, to / "mav0" / dir, fs::copy_options::recursive);
}

}  // namespace

TEST_CASE("msckf with Kalibr files gives the trajectory of the sensor.yaml files; the time shift is applied") {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "kalibr_run";
  const fs::path data = dir / "data";
  // 2 s at rest for the static initializer, then 2 s of motion.
  const crvios::sim::SimResult sim = crvios::test_support::render_preset(data, crvios::sim::Preset::Medium, 4.0, 7);
  REQUIRE(sim.frames > 70);

  const crvios::run::RunResult by_yaml = run(data, dir / "run_yaml", nullptr);
  const auto reference = t::read_lines((by_yaml.out_dir / "trajectory.tum").string());
  REQUIRE(by_yaml.summary.contains("ate_trans_rmse_m"));
  MESSAGE("sensor.yaml run: " << reference.size() << " poses, ATE " << by_yaml.summary["ate_trans_rmse_m"] << " m");
  REQUIRE(reference.size() > 40);
  CHECK(by_yaml.summary["ate_trans_rmse_m"].get<double>() < 0.1);
  CHECK(by_yaml.summary["calibration"]["source"] == "sensor.yaml");

  // Rendering and the reference run are the expensive part: one test case,
  // no subcases (doctest would repeat them per subcase).
  {
    INFO("Kalibr camchain + imu.yaml from the same calibration: identical trajectory");
    const t::KalibrFiles f = t::write_kalibr_from(data.string(), (dir / "kalibr").string());
    const crvios::run::RunResult by_kalibr = run(data, dir / "run_kalibr", &f);
    CHECK(by_kalibr.summary["calibration"]["source"] == "kalibr");
    CHECK(by_kalibr.summary["calibration"]["camchain"] == f.camchain);
    CHECK(t::read_lines((by_kalibr.out_dir / "trajectory.tum").string()) == reference);
  }

  {
    INFO("camera stamps 3 ms late, timeshift_cam_imu -3 ms: identical trajectory");
    constexpr int64_t kLate = 3'000'000;
    const fs::path late = dir / "late";
    write_late_copy(data, late, kLate);
    const t::KalibrFiles f = t::write_kalibr_from(data.string(), (dir / "kalibr_late").string(), {-3e-3, -3e-3});
    const crvios::run::RunResult shifted = run(late, dir / "run_late", &f);
    CHECK(t::read_lines((shifted.out_dir / "trajectory.tum").string()) == reference);
    CHECK(shifted.summary["frames_skipped_dataset"] == 0);
  }
}
