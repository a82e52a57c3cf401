// vins's online camera-IMU time offset end to end, through the host: a short
// realistic render whose IMU and ground truth are restamped by -20 ms (what
// `crvios sim --time-offset-ms 20` renders: t_d = -20 ms) while the written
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

}  // namespace

TEST_CASE("vins online time offset: a -20 ms offset on a short render is recovered within 1 ms") {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "vins_time_offset";
  const fs::path data = dir / "data";
  // The same render as the plugin test (cached when the cache is set).
  const crvios::sim::SimResult sim = crvios::test_support::render_preset(data, crvios::sim::Preset::Medium, 10.0, 4);
  REQUIRE(sim.frames > 180);
  // Image stamped t taken at IMU time t - 20 ms: the IMU clock's stamps move back by 20 ms.
  const int64_t offset_ns = 20'000'000;
  shift_stamps_by(data / "mav0" / "imu0" / "data.csv", -offset_ns);
  shift_stamps_by(data / "mav0" / "state_groundtruth_estimate0" / "data.csv", -offset_ns);

  const crvios::run::RunResult r = crvios::test_support::run_profile_text(kTdProfile, data, dir / "run");
  CHECK(r.summary["frames_failed"].get<int>() == 0);
  const std::vector<crvios::test_support::FrameRow> rows =
      crvios::test_support::read_frames_csv(r.out_dir / "calibration.csv");
  REQUIRE(rows.size() > 50);
  const double td_ms = std::stod(rows.back().at("time_offset_ms"));
  CHECK(rows.back().at("time_offset_estimated") == "1");
  // The first row after which |t_d - truth| stays below 1 ms.
  double converged_s = -1.0;
  const int64_t t0 = std::stoll(rows.front().at("t_ns"));
  for (auto it = rows.rbegin(); it != rows.rend(); ++it) {
    if (std::abs(std::stod(it->at("time_offset_ms")) + 20.0) >= 1.0) break;
    converged_s = 1e-9 * static_cast<double>(std::stoll(it->at("t_ns")) - t0);
  }
  MESSAGE("vins t_d at the end " << td_ms << " ms (truth -20), within 1 ms from " << converged_s
                                 << " s after the first estimate; ATE posyaw " << r.summary["ate_trans_rmse_m"]
                                 << " m");
  CHECK(std::abs(td_ms + 20.0) < 1.0);
  CHECK(converged_s >= 0.0);
  CHECK(r.summary["ate_trans_rmse_m"].get<double>() < 0.15);
}
