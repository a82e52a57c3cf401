// crvios plot RUN_DIR [--out DIR] [--groundtruth GT]: the run's figures as PNGs.
#include <iostream>

#include "command.hpp"
#include "crvios/host/plot/plot.hpp"

namespace {

std::function<int()> add_plot_command(CLI::App& app) {
  auto opts = std::make_shared<crvios::plot::PlotOptions>();
  auto groundtruth = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand(
      "plot", "Draw a run folder: trajectory.png (top view vs ground truth, posyaw-aligned), errors.png "
              "(error over time), adaptation.png (needs python3 with numpy and matplotlib)");
  sub->add_option("run_dir", opts->run_dir, "Run folder (trajectory.tum, frames.csv, summary.json)")->required();
  sub->add_option("--out", opts->out_dir, "Folder for the PNGs (default: the run folder)");
  sub->add_option("--groundtruth", *groundtruth,
                  "Ground truth (EuRoC csv or TUM) instead of the one named in summary.json");
  sub->add_option("--python", opts->python, "Python 3 interpreter with numpy and matplotlib")->capture_default_str();
  return [opts, groundtruth] {
    if (!groundtruth->empty()) opts->groundtruth = *groundtruth;
    const crvios::plot::PlotResult result = crvios::plot::plot_run(*opts);
    for (const std::string& note : result.notes) std::cerr << "crvios plot: " << note << "\n";
    for (const auto& png : result.pngs) std::cout << "wrote " << png.string() << "\n";
    return 0;
  };
}

}  // namespace

CRVIOS_COMMAND(55, add_plot_command);
