// The bench module on a short sequence rendered here: with msckf (stages
// through crvios.stage_times/1, named as plugins/msckf/src/stages.hpp
// documents, within each frame's time) and with the C example estimator
// imu_dead_reckoning (no stages: the report says so and keeps the totals).
// No time is compared with a bound; only the per-frame inequality
// "stages <= the frame", which holds by construction of thread CPU clocks.
#include <crvios/host/bench/bench.hpp>
#include <crvios/host/bench/frame_series.hpp>
#include <crvios/host/bench/stats.hpp>
#include <crvios/host/profile/profile.hpp>
#include <crvios/host/run/run.hpp>
#include <crvios/host/sim/simulator.hpp>
#include <crvios/test_support/sequences.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kRoot = fs::path(CRVIOS_TEST_TMP_DIR) / "bench";

/// 4 s of the medium preset (2 s at rest for the initializers), rendered once.
const fs::path& sequence() {
  static const fs::path dir = [] {
    const fs::path out = kRoot / "seq";
    REQUIRE(crvios::test_support::render_preset(out, crvios::sim::Preset::Medium, 4.0, 2).frames > 60);
    return out;
  }();
  return dir;
}

crvios::profile::Profile profile_of(const std::string& estimator) {
  const std::string text = R"({"name": "bench-)" + estimator + R"(", "estimator": {"plugin": ")" + estimator +
                           R"("}, "policies": [], "player": {"mode": "offline"}, "output": {"progress": false}})";
  return crvios::profile::parse_profile_text(text, "test profile", fs::current_path());
}

json bench(const std::string& estimator) {
  crvios::bench::BenchOptions o;
  o.dataset = sequence();
  o.out_dir = kRoot / ("bench-" + estimator);
  o.profile_file = "test profile";
  o.runs = 2;
  o.realtime_runs = 0;
  fs::remove_all(o.out_dir);
  return crvios::bench::run_bench(profile_of(estimator), o);
}

const std::vector<std::string> kMsckfStages = {
    "frontend.pyramids",   "frontend.tracking", "frontend.stereo",  "frontend.ransac", "frontend.detection",
    "backend.propagation", "backend.features",  "backend.pruning", "backend.update"};

}  // namespace

// The percentile itself is tested with crvios::core (tests/unit/core).
TEST_CASE("bench statistics: per-run summaries and the median over runs") {
  const json runs = json::array({crvios::bench::summarize({{"a", {1, 2, 3}}}),
                                 crvios::bench::summarize({{"a", {4, 5, 6}}, {"b", {1}}}),
                                 crvios::bench::summarize({{"a", {7, 8, 9}}})});
  const json m = crvios::bench::median_over_runs(runs);
  CHECK(m["a"]["median"].get<double>() == 5);
  CHECK(m["a"]["frames"].get<double>() == 3);
  CHECK(m["a"]["mean"].get<double>() == 5);
  CHECK_FALSE(m.contains("b"));  // the first run decides which statistics there are
}

TEST_CASE("bench series: the frames the back-end ran on apart, for an estimator that solves on some frames") {
  crvios::bench::FrameSeries s;
  crvios::run::FrameRecord r;
  r.outcome = crvios::run::FrameOutcome::Processed;
  r.has_stats = true;
  r.stats.frontend_ns = 3'000'000;
  for (int k = 0; k < 4; ++k) {
    const bool solved = k % 2 == 0;
    r.stats.backend_ns = solved ? 25'000'000 : 0;
    r.frame_cpu_ns = r.stats.frontend_ns + r.stats.backend_ns;
    s.on_frame(r);
  }
  CHECK(s.frames().at("frame_ms").size() == 4);
  CHECK(s.frames().at("backend_frame_ms") == std::vector<double>{28, 28});
  const json summary = crvios::bench::summarize(s.frames());
  CHECK(summary["frame_ms"]["mean"].get<double>() == doctest::Approx(15.5));
}

TEST_CASE("bench series from frame records: stages only for records that carry them") {
  crvios::bench::FrameSeries s;
  s.on_stages({"frontend.x", "backend.y"});
  crvios::run::FrameRecord r;
  r.outcome = crvios::run::FrameOutcome::Processed;
  r.frame_cpu_ns = 10'000'000;
  r.has_stats = true;
  r.stats.frontend_ns = 6'000'000;
  r.stats.backend_ns = -1;  // not reported
  r.stats.features_detected = 3;
  r.stats.features_tracked = 4;
  r.stage_ns = {5'000'000, 3'000'000};
  s.on_frame(r);
  r.stage_ns.clear();
  s.on_frame(r);
  r.outcome = crvios::run::FrameOutcome::Dropped;
  s.on_frame(r);
  CHECK(s.frames().at("frame_ms").size() == 2);
  CHECK(s.frames().at("frontend_ms") == std::vector<double>{6, 6});
  CHECK(s.frames().count("backend_ms") == 0);
  CHECK(s.frames().at("features") == std::vector<double>{7, 7});
  CHECK(s.stages().at("frontend.x") == std::vector<double>{5});
  CHECK(s.stages().at("backend.y") == std::vector<double>{3});
  CHECK(s.frames().at("unattributed_ms") == std::vector<double>{2});
}

TEST_CASE("bench with msckf: its stages from the extension, within each frame's time") {
  // Per frame, from the player's records (what the bench module collects).
  crvios::bench::FrameSeries series;
  crvios::run::RunOptions ro;
  ro.dataset = sequence();
  ro.out_dir = kRoot / "run-msckf";
  ro.progress = false;
  ro.observer = &series;
  fs::remove_all(ro.out_dir);
  const crvios::run::RunResult r = crvios::run::run_profile(profile_of("msckf"), ro);
  REQUIRE(r.stats.frames_processed > 60);
  CHECK(series.stage_names() == kMsckfStages);
  const auto& frames = series.frames().at("frame_ms");
  const auto& outside = series.frames().at("unattributed_ms");
  REQUIRE(outside.size() == frames.size());
  REQUIRE(frames.size() == r.stats.frames_processed);
  size_t within = 0;
  for (size_t k = 0; k < frames.size(); ++k) within += outside[k] >= 0.0 ? 1 : 0;
  CHECK(within == frames.size());
  for (const auto& name : kMsckfStages) {
    REQUIRE(series.stages().count(name) == 1);
    CHECK(series.stages().at(name).size() == frames.size());
  }

  // The report: the same stages, summarized.
  const json report = bench("msckf");
  const json& stages = report["stages"];
  CHECK(stages["available"].get<bool>());
  CHECK(stages["extension"] == "crvios.stage_times/1");
  CHECK(stages["names"].get<std::vector<std::string>>() == kMsckfStages);
  CHECK_FALSE(stages.contains("note"));
  REQUIRE(stages["per_run"].size() == 2);
  const json& m = stages["median_over_runs"];
  for (const char* busy : {"frontend.pyramids", "frontend.tracking", "frontend.detection"})
    CHECK(m[busy]["median"].get<double>() > 0.0);
  double sum = 0.0;
  for (const auto& name : kMsckfStages) sum += m[name]["median"].get<double>();
  const json& off = report["offline"]["median_over_runs"];
  MESSAGE("msckf: sum of stage medians " << sum << " ms, frame median " << off["frame_ms"]["median"] << " ms");
  CHECK(off["frame_ms"]["frames"].get<double>() > 60);
  CHECK(off.contains("frontend_ms"));
  CHECK(off.contains("backend_ms"));
  CHECK(fs::exists(kRoot / "bench-msckf" / "bench.json"));
  const std::string table = crvios::bench::bench_table(report);
  for (const auto& name : kMsckfStages) CHECK(table.find(name) != std::string::npos);
  CHECK(table.find("(in no stage)") != std::string::npos);
}

TEST_CASE("bench with an estimator without the extension: totals only, and it says so") {
  const json report = bench("imu_dead_reckoning");
  const json& stages = report["stages"];
  CHECK_FALSE(stages["available"].get<bool>());
  CHECK(stages["names"].empty());
  CHECK_FALSE(stages.contains("median_over_runs"));
  REQUIRE(stages.contains("note"));
  CHECK(stages["note"].get<std::string>().find("does not report per-stage times") != std::string::npos);
  const json& off = report["offline"]["median_over_runs"];
  CHECK(off["frame_ms"]["frames"].get<double>() > 60);
  CHECK(off.contains("backend_ms"));        // it reports its integration time
  CHECK_FALSE(off.contains("frontend_ms"));  // and no front-end (-1)
  CHECK_FALSE(off.contains("unattributed_ms"));
  const std::string table = crvios::bench::bench_table(report);
  CHECK(table.find("imu_dead_reckoning does not report per-stage times") != std::string::npos);
  const size_t frontend_line = table.find("front-end total");
  REQUIRE(frontend_line != std::string::npos);
  CHECK(table.substr(frontend_line, table.find('\n', frontend_line) - frontend_line).find("not reported") !=
        std::string::npos);
}
