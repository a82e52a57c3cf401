#include "crvios/host/bench/bench.hpp"

#include <crvios/stage_times.h>

#include "crvios/host/bench/frame_series.hpp"
#include "crvios/host/bench/stats.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/run/run.hpp"
#include "crvios/host/run/run_log.hpp"

namespace crvios::bench {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void say(const BenchOptions& o, const std::string& line) {
  if (o.progress != nullptr) *o.progress << "bench: " << line << "\n" << std::flush;
}

run::RunResult play(const profile::Profile& profile, const BenchOptions& o, const fs::path& dir,
                    run::PlayerObserver* observer) {
  run::RunOptions ro;
  ro.dataset = o.dataset;
  ro.out_dir = dir;
  ro.progress = false;
  ro.observer = observer;
  return run::run_profile(profile, ro);
}

/// The "stages" section: which stages, or why there are none.
json stages_section(const std::string& estimator, const FrameSeries& first_run, bool asked) {
  json s;
  s["extension"] = CRVIOS_EXT_STAGE_TIMES;
  s["names"] = first_run.stage_names();
  s["available"] = asked && !first_run.stage_names().empty();
  if (first_run.stage_names().empty())
    s["note"] = estimator + " does not report per-stage times (no " CRVIOS_EXT_STAGE_TIMES
                "): front-end, back-end and whole-frame totals only";
  else if (!asked)
    s["note"] = "per-stage times not collected (--no-stages)";
  return s;
}

}  // namespace

json run_bench(const profile::Profile& base, const BenchOptions& o) {
  if (o.runs < 1) throw InputError("--runs must be >= 1");
  if (o.realtime_runs < 0) throw InputError("--realtime-runs must be >= 0");
  profile::Profile profile = base;
  profile.output.progress = false;
  const fs::path out = o.out_dir.empty() ? run::default_run_dir("bench-" + profile.name) : o.out_dir;
  fs::create_directories(out);

  json report;
  report["profile"] = profile.name;
  report["profile_file"] = o.profile_file;
  report["estimator"] = profile.estimator.plugin;
  report["dataset"] = o.dataset.string();
  report["folder"] = out.string();
  report["runs"] = o.runs;
  report["realtime_runs"] = o.realtime_runs;
  report["time_unit"] = "thread-CPU ms per stereo frame";

  // 1. Offline runs: frame totals and stages from the player's records.
  profile::Profile offline = profile;
  offline.player.mode = profile::PlayerMode::Offline;
  json per_run = json::array(), stage_runs = json::array(), stages;
  json params = json::object();
  for (int k = 0; k < o.runs; ++k) {
    say(o, "offline run " + std::to_string(k + 1) + "/" + std::to_string(o.runs));
    FrameSeries series(o.stages);
    const run::RunResult r = play(offline, o, out / ("offline-" + std::to_string(k + 1)), &series);
    json stats = summarize(series.frames());
    if (r.summary.contains("ate_trans_rmse_m")) stats["ate_trans_rmse_m"] = {{"value", r.summary["ate_trans_rmse_m"]}};
    stats["estimator_cpu_seconds"] = {{"value", r.summary["estimator_cpu_seconds"]}};
    per_run.push_back(stats);
    if (!series.stages().empty()) stage_runs.push_back(summarize(series.stages()));
    if (k == 0) stages = stages_section(profile.estimator.plugin, series, o.stages);
    params = r.summary["parameters_final"];
  }
  report["offline"] = {{"per_run", per_run}, {"median_over_runs", median_over_runs(per_run)}};
  report["parameters"] = params;
  if (!stage_runs.empty()) {
    stages["per_run"] = stage_runs;
    stages["median_over_runs"] = median_over_runs(stage_runs);
  }
  report["stages"] = stages;

  // 2. Real-time runs.
  const auto latency_of = [](const json& summary) {
    json latency = json::object();
    if (!summary.contains("pose_latency")) return latency;
    for (const char* key : {"p50_ms", "p95_ms", "p99_ms", "max_ms"})
      if (summary["pose_latency"].contains(key)) latency[key] = summary["pose_latency"][key];
    return latency;
  };
  profile::Profile realtime = profile;
  if (realtime.player.mode != profile::PlayerMode::Realtime) {
    realtime.player.mode = profile::PlayerMode::Realtime;
    realtime.player.rate = 1.0;
  }
  json rt_runs = json::array();
  for (int k = 0; k < o.realtime_runs; ++k) {
    say(o, "real-time run " + std::to_string(k + 1) + "/" + std::to_string(o.realtime_runs) +
               " (takes the sequence's length)");
    const run::RunResult r = play(realtime, o, out / ("realtime-" + std::to_string(k + 1)), nullptr);
    const json& s = r.summary;
    rt_runs.push_back({{"cpu_seconds", {{"value", s["cpu_seconds"]}}},
                       {"sequence_seconds", {{"value", s["sequence_seconds"]}}},
                       {"cpu_usage_percent", {{"value", s["cpu_usage_percent"]}}},
                       {"frames_total", {{"value", s["frames_total"]}}},
                       {"frames_lost_lag", {{"value", s["frames_lost_lag"]}}},
                       {"pose_latency_ms", latency_of(s)}});
  }
  if (o.realtime_runs > 0)
    report["realtime"] = {{"rate", realtime.player.rate},
                          {"queue_size", realtime.player.queue_size},
                          {"per_run", rt_runs},
                          {"median_over_runs", median_over_runs(rt_runs)}};
  run::write_file_atomically(out / "bench.json", report.dump(2) + "\n");
  return report;
}

}  // namespace crvios::bench
