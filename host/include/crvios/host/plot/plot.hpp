// `crvios plot RUN_DIR`: the figures of a run folder as PNGs, so that a user
// sees a run without writing code. The alignment and the per-pose errors are
// computed here with the host's evaluation (posyaw, as summary.json's ATE and
// `crvios eval`); the drawing is scripts/plot_run.py (matplotlib), which
// reuses scripts/plot_trajectory.py and scripts/plot_adaptation.py.
//
// Written to the output folder: trajectory.png (top view x-y of the aligned
// estimate against ground truth), errors.png (translation and rotation error
// over time; only with ground truth), adaptation.png (Phi, Lambda, core usage,
// drops and losses over time), and the evaluation the figures show:
// aligned.tum, errors.csv, ate.json.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace crvios::plot {

struct PlotOptions {
  std::filesystem::path run_dir;
  std::filesystem::path out_dir;  ///< "" = run_dir
  /// Overrides summary.json's "groundtruth" (e.g. a run made elsewhere).
  std::optional<std::filesystem::path> groundtruth;
  std::string python = "/usr/bin/python3";
  /// Folder with plot_run.py; "" = found (see find_scripts_dir).
  std::filesystem::path scripts_dir;
};

struct PlotResult {
  std::vector<std::filesystem::path> pngs;
  /// What the figures lack and why (no ground truth ...).
  std::vector<std::string> notes;
};

/// Why plotting cannot work here (python3, numpy or matplotlib missing, with
/// the command that installs them), or "" when it can.
std::string plotting_unavailable(const std::string& python = "/usr/bin/python3");

/// $CRVIOS_SCRIPTS_DIR, <exe>/../share/crvios/scripts (an install), the
/// source tree's scripts/ (the build tree): the first holding plot_run.py.
/// Throws std::runtime_error naming the places looked at.
std::filesystem::path find_scripts_dir();

/// Writes the figures. Throws InputError for a folder that is not a run
/// (missing trajectory.tum, frames.csv, unreadable summary.json or ground
/// truth), std::runtime_error when python cannot draw.
PlotResult plot_run(const PlotOptions& options);

}  // namespace crvios::plot
