// The okvis plugin end to end, through the host (`crvios run`'s code path),
// on a short realistic sequence rendered here, scored against its ground
// truth.
#include <crvios/test_support/runs.hpp>
#include <crvios/test_support/sequences.hpp>

#include <doctest/doctest.h>

#include <filesystem>

namespace fs = std::filesystem;

namespace {

// The baseline profile (profiles/okvis.json) without the progress line.
const char* kProfile = R"({
  "name": "okvis-test",
  "estimator": {"plugin": "okvis", "params": {"frontend.max_features": 200, "backend.keyframe_window": 5,
                                                "backend.imu_window": 3, "backend.max_iterations": 10}, "config": {}},
  "policies": [],
  "player": {"mode": "offline"},
  "output": {"progress": false}
})";

}  // namespace

TEST_CASE("okvis plugin on a short realistic rendered sequence: tracks with a bounded ATE") {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "okvis_sim_medium";
  const fs::path data = dir / "data";
  const crvios::sim::SimResult sim = crvios::test_support::render_preset(data, crvios::sim::Preset::Medium, 6.0, 4);
  REQUIRE(sim.frames > 110);
  const crvios::run::RunResult r = crvios::test_support::run_profile_text(kProfile, data, dir / "run");
  const nlohmann::json& s = r.summary;
  REQUIRE(s.contains("ate_trans_rmse_m"));
  const double ate_t = s["ate_trans_rmse_m"].get<double>(), ate_r = s["ate_rot_rmse_deg"].get<double>();
  MESSAGE("okvis, rendered medium, " << sim.frames << " frames: ATE posyaw " << ate_t << " m, " << ate_r << " deg over "
                                     << s["ate_matched_poses"] << " poses");
  CHECK(s["frames_failed"].get<int>() == 0);
  CHECK(s["estimator_resets"].get<int>() == 0);
  CHECK(s["ate_matched_poses"].get<int>() > 90);
  CHECK(ate_t < 0.03);
  CHECK(ate_r < 2.0);
}
