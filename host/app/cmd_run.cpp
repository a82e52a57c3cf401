// crvios run PROFILE.json --dataset DIR|FILE.bag [--calib camchain-imucam.yaml [--imu imu.yaml] | --calib DIR]
//     [--out DIR] [--start S] [--duration S]
//     [--groundtruth FILE] [--set id=value]...
#include <filesystem>
#include <iostream>

#include "command.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/profile/profile.hpp"
#include "crvios/host/run/run.hpp"

namespace {

struct RunArgs {
  std::string profile;
  std::string dataset;
  std::string out;
  std::string groundtruth;
  std::string calib;
  std::string imu;
  std::vector<std::string> sets;
  double start_s = 0.0, duration_s = 0.0;
  CLI::Option* start_option = nullptr;
  CLI::Option* duration_option = nullptr;
  bool quiet = false;
};

int run_command(const RunArgs& args) {
  crvios::profile::Profile profile = crvios::profile::load_profile(args.profile);
  for (const auto& s : args.sets) crvios::profile::apply_override(profile, s);
  crvios::run::RunOptions options;
  options.dataset = args.dataset;
  options.out_dir = args.out;
  if (!args.groundtruth.empty()) options.groundtruth = args.groundtruth;
  // --calib FILE: Kalibr's camchain; --calib DIR: EuRoC sensor.yaml files
  // (what calibrates a bag, which has none of its own).
  std::error_code ec;
  if (!args.calib.empty() && std::filesystem::is_directory(args.calib, ec)) {
    options.calibration_dir = args.calib;
    if (!args.imu.empty())
      throw crvios::InputError("--imu " + args.imu + ": a Kalibr imu.yaml goes with a Kalibr camchain (--calib FILE); " +
                               args.calib + " is a folder of sensor.yaml files, which calibrate the IMU too");
  } else {
    options.kalibr_camchain = args.calib;
  }
  options.kalibr_imu = args.imu;
  options.progress = !args.quiet;
  if (args.start_option->count() > 0) options.play_window.start_s = args.start_s;
  if (args.duration_option->count() > 0) options.play_window.duration_s = args.duration_s;
  const crvios::run::RunResult result = crvios::run::run_profile(profile, options);
  const auto& s = result.summary;
  std::cout << "run folder: " << result.out_dir.string() << "\n"
            << "frames: " << s["frames_total"] << " total, " << s["frames_processed"] << " processed, "
            << s["frames_dropped_policy"] << " dropped by policies, " << s["frames_lost_lag"] << " lost to lag, "
            << s["frames_failed"] << " failed, " << s["frames_skipped_dataset"] << " skipped (dataset)"
            << (s["frames_skipped_dataset"].get<int64_t>() + s["frames_failed"].get<int64_t>() > 0
                    ? "; reasons in log.txt"
                    : "")
            << "\n"
            << "cpu: " << s["cpu_seconds"].get<double>() << " s for " << s["sequence_seconds"].get<double>()
            << " s of sequence (" << s["cpu_usage_percent"].get<double>() << " %), wall "
            << s["wall_seconds"].get<double>() << " s\n";
  if (s.contains("ate_trans_rmse_m"))
    std::cout << "ATE (posyaw, " << s["ate_matched_poses"] << " poses): " << s["ate_trans_rmse_m"].get<double>()
              << " m, " << s["ate_rot_rmse_deg"].get<double>() << " deg\n";
  else if (s.contains("ate_error"))
    std::cout << "ATE: not computed: " << s["ate_error"].get<std::string>() << "\n";
  return 0;
}

}  // namespace

CRVIOS_COMMAND(10, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<RunArgs>();
  CLI::App* sub = app.add_subcommand("run", "Run a profile on a EuRoC-format dataset folder or a ROS 1 bag");
  sub->add_option("profile", args->profile, "Profile JSON file")->required();
  sub->add_option("--dataset", args->dataset, "Dataset folder (holding mav0/), or a ROS 1 bag (*.bag; topics from the profile's dataset.topics, "
                  "calibration from --calib)")
      ->required();
  CLI::Option* calib = sub->add_option(
      "--calib", args->calib,
      "Kalibr camchain-imucam.yaml instead of the cameras' sensor.yaml (its timeshift_cam_imu is applied: "
      "t_imu = t_cam + shift), or a folder of EuRoC sensor.yaml files (cam0/, cam1/, imu0/, or mav0/ of them); a bag "
      "needs one of the two");
  sub->add_option("--imu", args->imu,
                  "Kalibr imu.yaml (noise densities, random walks, update_rate); without it they come from "
                  "imu0/sensor.yaml")
      ->needs(calib);
  sub->add_option("--out", args->out, "Run folder (default runs/<profile-name>-<UTC time>)");
  sub->add_option("--groundtruth", args->groundtruth,
                  "Ground truth (EuRoC csv or TUM) when the dataset has no state_groundtruth_estimate0");
  sub->add_option("--set", args->sets,
                  "Override a parameter: id=value (estimator) or policy:id=value (a policy's own); repeatable");
  args->start_option = sub->add_option("--start", args->start_s,
                  "Play from this many seconds after the first frame: no IMU before the first played frame, as a start "
                  "in flight (OpenVINS's bag_start)");
  args->duration_option = sub->add_option("--duration", args->duration_s,
                  "Play this many seconds from the first played frame (clipped at the end; OpenVINS's bag_durr)");
  sub->add_flag("--quiet", args->quiet, "No progress line");
  return [args] { return run_command(*args); };
});
