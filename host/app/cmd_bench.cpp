// crvios bench [PROFILE.json] --dataset DIR [--runs N] [--realtime-runs M] [--out DIR] [--set id=value]... [--json]
//
// The command line of the speed benchmark; the benchmark itself is the
// bench module (crvios/host/bench/bench.hpp).
#include <iostream>

#include "command.hpp"
#include "crvios/host/bench/bench.hpp"
#include "crvios/host/profile/profile.hpp"

namespace {

struct BenchArgs {
  std::string profile = "profiles/msckf.json";
  std::string dataset;
  std::string out;
  std::vector<std::string> sets;
  bool json_out = false;
  crvios::bench::BenchOptions bench;  ///< runs, realtime_runs, stages bound directly
};

int bench_command(BenchArgs args) {
  crvios::profile::Profile profile = crvios::profile::load_profile(args.profile);
  for (const auto& s : args.sets) crvios::profile::apply_override(profile, s);
  args.bench.dataset = args.dataset;
  args.bench.out_dir = args.out;
  args.bench.profile_file = args.profile;
  args.bench.progress = &std::cerr;
  const nlohmann::json report = crvios::bench::run_bench(profile, args.bench);
  if (args.json_out)
    std::cout << report.dump(2) << "\n";
  else
    std::cout << crvios::bench::bench_table(report);
  return 0;
}

}  // namespace

CRVIOS_COMMAND(35, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* sub = app.add_subcommand("bench", "Speed benchmark: per-stage CPU time per frame, CPU usage in real time");
  sub->add_option("profile", args->profile, "Profile JSON file")->capture_default_str();
  sub->add_option("--dataset", args->dataset, "Dataset folder (holding mav0/)")->required();
  sub->add_option("--out", args->out, "Bench folder (default runs/bench-<profile-name>-<UTC time>)");
  sub->add_option("--runs", args->bench.runs, "Offline runs (the median over runs is reported)")->capture_default_str();
  sub->add_option("--realtime-runs", args->bench.realtime_runs, "Runs in the real-time player (0: none)")
      ->capture_default_str();
  sub->add_option("--set", args->sets, "Override a parameter: id=value (as crvios run); repeatable");
  sub->add_flag("!--no-stages", args->bench.stages,
                "Do not report the estimator's per-stage times (extension crvios.stage_times/1)");
  sub->add_flag("--json", args->json_out, "Print bench.json instead of the table");
  return [args] { return bench_command(*args); };
});
