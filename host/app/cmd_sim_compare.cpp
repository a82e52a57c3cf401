// `crvios sim-compare`: how close a simulated sequence is to a real one
// (image statistics over the same timestamps, IMU residual band powers).
#include "command.hpp"
#include "crvios/host/realism/compare.hpp"

#include <iostream>

namespace {

std::function<int()> add_sim_compare_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("sim-compare", "Realism report: a simulated EuRoC sequence against a real one");
  auto o = std::make_shared<crvios::realism::CompareOptions>();
  cmd->add_option("--real", o->real_dir, "Real EuRoC folder (contains mav0/)")->required();
  cmd->add_option("--sim", o->sim_dir,
                  "Simulated folder, rendered at the real frame times (crvios sim --frames-from REAL)")
      ->required();
  cmd->add_option("--out", o->out_dir, "Writes side_by_side.png (real | sim, same instant) and report.json here");
  cmd->add_option("--real-groundtruth", o->real_groundtruth,
                  "Ground truth of the real IMU (ASL csv or TUM; default: the folder's own, if any)");
  cmd->add_option("--fast-threshold", o->stats.fast_threshold, "FAST threshold, grey levels (default 20)");
  return [o]() -> int {
    const crvios::realism::CompareResult r = crvios::realism::compare(*o);
    crvios::realism::print_table(std::cout, r);
    return 0;
  };
}

}  // namespace

CRVIOS_COMMAND(65, add_sim_compare_command);
