// `crvios bench`: the speed benchmark of an estimator profile. It reports
// numbers, it asserts none:
//  1. N offline runs of the profile through run_profile (what `crvios run`
//     does); from the player's frame records of each run the per-frame
//     thread-CPU times (FrameSeries): median, p95 and mean per run, then
//     the median over runs. An estimator with crvios.stage_times/1 adds one
//     series per stage; one without it gets front-end, back-end and
//     whole-frame totals only, and the report says so.
//  2. M runs in the real-time player (rate 1 unless the profile sets one):
//     process CPU seconds per sequence second and frames lost to lag.
// Everything lands in the bench folder: one run folder per run and
// bench.json (the returned report).
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <ostream>
#include <string>

#include "crvios/host/profile/profile.hpp"

namespace crvios::bench {

struct BenchOptions {
  std::filesystem::path dataset;  ///< folder holding mav0/
  std::filesystem::path out_dir;  ///< "" = runs/bench-<profile name>-<UTC time>
  std::string profile_file;       ///< as the user named it, for the report
  int runs = 3;                   ///< offline runs, >= 1
  int realtime_runs = 1;          ///< real-time runs, >= 0
  bool stages = true;             ///< report the estimator's stages when it has them
  std::ostream* progress = nullptr;  ///< "bench: offline run 1/3" lines; null: none
};

/// Runs the benchmark and writes bench.json. Throws crvios::InputError for
/// bad options or input (and whatever run_profile throws).
nlohmann::json run_bench(const profile::Profile& profile, const BenchOptions& options);

/// The table `crvios bench` prints for a report of run_bench.
std::string bench_table(const nlohmann::json& report);

}  // namespace crvios::bench
