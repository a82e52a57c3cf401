// vins's online camera-IMU time offset end to end, through the host: a short
// realistic render whose IMU and ground truth are restamped by -t_d (t_d =
// -20 ms is what `crvios sim --time-offset-ms 20` renders; +20 ms puts each
// frame's slot past the IMU the host has given) while the written
// calibration says 0. The window must bring t_d to within 1 ms and report
// it through crvios.calibration_estimate/1 (calibration.csv).
#include <crvios/test_support/runs.hpp>
#include <crvios/test_support/sequences.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const char* kTdProfile = R"({
  "name": "vins-td-test",
  "estimator": {"plugin": "vins", "params": {"frontend.max_features": 150, "backend.max_iterations": 8,
                                               "backend.window_size": 10, "calibration.time_offset": 1},
                "config": {}},
  "policies": [],
  "player": {"mode": "offline"},
  "dataset": {"cameras": 1},
  "output": {"progress": false}
})";

/// Rewrites an ASL data.csv with every stamp moved by delta_ns (comments kept).
void shift_stamps_by(const fs::path& csv, int64_t delta_ns) {
  std::ifstream in(csv);
  REQUIRE(in);
  std::ostringstream out;
  std::string line;
  while (std::getline(in, line)) {
    const size_t comma = line.find(',');
    if (line.empty() || line[0] == '#' || comma == std::string::npos) {
      out << line << '\n';
      continue;
    }
    out << std::stoll(line.substr(0, comma)) + delta_ns << line.substr(comma) << '\n';
  }
  in.close();
  std::ofstream(csv) << out.str();
}

/// Renders (or copies from the cache) the 10 s sequence, restamps its IMU
/// clock so that t_d = td_ms, runs vins with t_d online and checks that t_d
/// ends, and stays from some frame on, within tolerance_ms of td_ms.
void check_recovered(double td_ms, double tolerance_ms, const std::string& name) {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / name;
  const fs::path data = dir / "data";
  // A render left by an earlier run of the test is restamped already: the
  // shift below would add up (t_d -40 ms against a truth of -20).
  fs::remove_all(dir);
  // The same render as the plugin test (cached when the cache is set).
  const crvios::sim::SimResult sim = crvios::test_support::render_preset(data, crvios::sim::Preset::Medium, 10.0, 4);
  REQUIRE(sim.frames > 180);
  // The image stamped t was taken at IMU time t + t_d: the IMU clock's
  // stamps (and the ground truth's) move by +t_d against the images'.
  const int64_t td_ns = static_cast<int64_t>(std::llround(td_ms * 1e6));
  shift_stamps_by(data / "mav0" / "imu0" / "data.csv", td_ns);
  shift_stamps_by(data / "mav0" / "state_groundtruth_estimate0" / "data.csv", td_ns);

  const crvios::run::RunResult r = crvios::test_support::run_profile_text(kTdProfile, data, dir / "run");
  CHECK(r.summary["frames_failed"].get<int>() == 0);
  const std::vector<crvios::test_support::FrameRow> rows =
      crvios::test_support::read_frames_csv(r.out_dir / "calibration.csv");
  REQUIRE(rows.size() > 50);
  const double final_ms = std::stod(rows.back().at("time_offset_ms"));
  CHECK(rows.back().at("time_offset_estimated") == "1");
  // The first row after which |t_d - truth| stays below the tolerance.
  double converged_s = -1.0;
  const int64_t t0 = std::stoll(rows.front().at("t_ns"));
  for (auto it = rows.rbegin(); it != rows.rend(); ++it) {
    if (std::abs(std::stod(it->at("time_offset_ms")) - td_ms) >= tolerance_ms) break;
    converged_s = 1e-9 * static_cast<double>(std::stoll(it->at("t_ns")) - t0);
  }
  MESSAGE("vins t_d at the end " << final_ms << " ms (truth " << td_ms << "), within " << tolerance_ms << " ms from " << converged_s
                                 << " s after the first estimate; ATE posyaw " << r.summary["ate_trans_rmse_m"]
                                 << " m");
  CHECK(std::abs(final_ms - td_ms) < tolerance_ms);
  CHECK(converged_s >= 0.0);
  CHECK(r.summary["ate_trans_rmse_m"].get<double>() < 0.05);
}

}  // namespace

TEST_CASE("vins online time offset: t_d = -20 ms (crvios sim --time-offset-ms 20) recovered within 1 ms") {
  check_recovered(-20.0, 1.0, "vins_time_offset_minus20");
}

TEST_CASE("vins online time offset: t_d = +20 ms (each frame waits for the IMU) within 2.5 ms") {
  // On this 10 s render t_d is still climbing at the end (18.1 ms; on the
  // 84 s V1_02 renders it ends within 1 ms, experiments/vins-time-offset):
  // the looser bound guards the waiting path at a test's length.
  check_recovered(20.0, 2.5, "vins_time_offset_plus20");
}
