// crvios eval: scores an estimated trajectory against ground truth (ATE after
// alignment and relative error, rpg_trajectory_evaluation definitions).
#include <cstdio>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/eval/ate.hpp"
#include "crvios/host/eval/relative_error.hpp"
#include "crvios/host/eval/report.hpp"
#include "crvios/host/eval/trajectory.hpp"

namespace {

struct EvalOptions {
  std::string gt, est, align = "posyaw", aligned_out, errors_out;
  double max_dt_s = crvios::eval::kDefaultMaxDtS;
  bool json = false;
};

void print_text(const crvios::eval::AteResult& ate, const std::vector<crvios::eval::RelativeErrorResult>& re,
                const EvalOptions& o, double gt_length) {
  std::printf("ATE (alignment %s, %zu matched poses, max dt %.3f s)\n", crvios::eval::to_string(ate.alignment).c_str(),
              ate.matched, o.max_dt_s);
  std::printf("  translation  rmse %.4f m   mean %.4f m   median %.4f m   max %.4f m\n", ate.trans_rmse_m,
              ate.trans_mean_m, ate.trans_median_m, ate.trans_max_m);
  std::printf("  rotation     rmse %.4f deg mean %.4f deg median %.4f deg max %.4f deg\n", ate.rot_rmse_deg,
              ate.rot_mean_deg, ate.rot_median_deg, ate.rot_max_deg);
  if (ate.alignment == crvios::eval::Alignment::Sim3) std::printf("  scale        %.6f\n", ate.scale);
  std::printf("Relative error (sub-trajectories of 10..50 %% of the %.2f m ground-truth path)\n", gt_length);
  std::printf("  %8s %6s | %9s %9s %9s | %9s %9s %9s\n", "length_m", "count", "trans%rms", "trans%avg", "trans%med",
              "deg/m rms", "deg/m avg", "deg/m med");
  for (const auto& r : re) {
    if (r.count == 0) {
      std::printf("  %8.2f %6zu | too few sub-trajectories\n", r.length_m, r.count);
      continue;
    }
    std::printf("  %8.2f %6zu | %9.3f %9.3f %9.3f | %9.4f %9.4f %9.4f\n", r.length_m, r.count, r.trans_pct.rmse,
                r.trans_pct.mean, r.trans_pct.median, r.rot_deg_per_m.rmse, r.rot_deg_per_m.mean,
                r.rot_deg_per_m.median);
  }
}

// Repeated timestamps occur in real VIO outputs (evo's V1_02 test estimate
// has 4); rpg and evo keep them, so eval does too, but says so.
crvios::eval::Trajectory read_for_eval(const std::string& path) {
  crvios::eval::ReadOptions options;
  options.allow_equal_times = true;
  crvios::eval::ReadReport report;
  auto traj = crvios::eval::read_trajectory(path, options, &report);
  if (report.equal_times > 0)
    std::cerr << "crvios eval: warning: " << path << ":" << report.first_equal_line << ": " << report.equal_times
              << " pose(s) repeat the previous timestamp; kept (each is associated with its own ground-truth pose)\n";
  return traj;
}

std::function<int()> add_eval_command(CLI::App& app) {
  auto opts = std::make_shared<EvalOptions>();
  CLI::App* sub = app.add_subcommand(
      "eval", "Score an estimated trajectory against ground truth (ATE, relative error; rpg_trajectory_evaluation)");
  sub->add_option("--gt", opts->gt, "ground truth: EuRoC ASL csv (ns) or TUM")->required();
  sub->add_option("--est", opts->est, "estimate: TUM (t x y z qx qy qz qw) or EuRoC csv")->required();
  sub->add_option("--align", opts->align, "alignment over all matched poses")
      ->check(CLI::IsMember({"posyaw", "se3", "sim3", "none"}))
      ->capture_default_str();
  sub->add_option("--max-dt", opts->max_dt_s, "association tolerance in seconds (|t_est - t_gt| < max-dt)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_flag("--json", opts->json, "print machine-readable JSON");
  sub->add_option("--aligned-out", opts->aligned_out, "write the aligned estimate (all poses) to this TUM file");
  sub->add_option("--errors-out", opts->errors_out, "write per-pose ATE errors to this csv file");
  return [opts]() {
    using namespace crvios::eval;
    const Trajectory gt = read_for_eval(opts->gt);
    const Trajectory est = read_for_eval(opts->est);
    const Alignment alignment = parse_alignment(opts->align);
    const AteResult ate = compute_ate(gt, est, alignment, opts->max_dt_s);
    const auto re = compute_relative_error(gt, est, default_re_fractions(), alignment, opts->max_dt_s);
    if (!opts->aligned_out.empty()) write_tum(opts->aligned_out, ate.aligned_est);
    if (!opts->errors_out.empty()) write_errors_csv(opts->errors_out, ate);
    const double gt_length = path_length(gt);
    if (opts->json) {
      nlohmann::json j = {{"gt", opts->gt},
                          {"est", opts->est},
                          {"gt_poses", gt.size()},
                          {"est_poses", est.size()},
                          {"gt_length_m", gt_length},
                          {"max_dt_s", opts->max_dt_s},
                          {"ate", to_json(ate)},
                          {"relative_error", to_json(re)}};
      std::cout << j.dump(2) << "\n";
    } else {
      print_text(ate, re, *opts, gt_length);
    }
    return 0;
  };
}

}  // namespace

CRVIOS_COMMAND(50, add_eval_command);
