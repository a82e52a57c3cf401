// `crvios sim`: renders a synthetic EuRoC-format stereo-inertial sequence.
#include "command.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/sim/simulator.hpp"

#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <sstream>

namespace {

void parse_effects(const std::string& list, crvios::sim::ImageEffects& effects) {
  effects.motion_blur = effects.exposure_changes = effects.sensor_noise = false;
  if (list == "none") return;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "blur") effects.motion_blur = true;
    else if (item == "exposure") effects.exposure_changes = true;
    else if (item == "noise") effects.sensor_noise = true;
    else if (item == "all") effects.motion_blur = effects.exposure_changes = effects.sensor_noise = true;
    else
      throw crvios::InputError("--effects: unknown effect '" + item +
                               "' (expected a comma-separated list of blur, exposure, noise; or all / none)");
  }
}

Eigen::Vector3d parse_vector(const std::string& option, const std::string& text) {
  std::stringstream ss(text);
  std::string item;
  std::vector<double> v;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw crvios::InputError(option + ": expected three comma-separated numbers x,y,z, found '" + text + "'");
    }
  }
  if (v.size() != 3) throw crvios::InputError(option + ": expected three comma-separated numbers x,y,z, found '" + text + "'");
  return {v[0], v[1], v[2]};
}

std::function<int()> add_sim_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("sim", "Render a synthetic EuRoC-format stereo-inertial sequence");
  struct Args {
    std::string out, trajectory, preset, calib, effects, bias_gyro, bias_accel, frames_from;
    double duration = 0, exposure_ms = 15, time_offset_ms = 0;
    crvios::sim::CalibrationErrorOptions calib_error;
    bool no_calib_error = false, no_imu_vibration = false;
    uint64_t seed = 1;
    bool noise_free = false, mono = false, no_images = false, clean = false;
    int threads = 0;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("--out", args->out, "Output folder (gets mav0/...)")->required();
  auto* traj = cmd->add_option("--trajectory", args->trajectory,
                               "Ground-truth file to replay: EuRoC ASL csv (ns) or TUM (s)");
  auto* preset = cmd->add_option("--preset", args->preset, "Procedural motion: easy, medium or difficult (default medium)");
  traj->excludes(preset);
  cmd->add_option("--duration", args->duration, "Sequence length in s, the initial rest included (default: whole file / 60 s for a preset)");
  cmd->add_option("--seed", args->seed, "Seed of textures, objects, motion and noise (default 1)");
  cmd->add_option("--calib", args->calib, "Calibration folder with EuRoC sensor.yaml files (default: built-in EuRoC rig)");
  cmd->add_flag("--clean", args->clean,
                "The clean renderer (dense texture, no camera effects unless --effects): for unit tests; the default is "
                "the realistic camera and room, calibrated against real EuRoC frames");
  cmd->add_option("--effects", args->effects,
                  "With --clean: comma list of blur,exposure,noise, or all/none (default none; all for --preset difficult)");
  auto* exposure = cmd->add_option("--exposure-ms", args->exposure_ms,
                                   "Exposure time for motion blur, ms (default 15 with --clean, 6 realistic)");
  cmd->add_flag("--noise-free", args->noise_free, "No IMU noise or bias (unless given), no image noise");
  cmd->add_flag("--mono", args->mono, "cam0 only");
  cmd->add_option("--bias-gyro", args->bias_gyro, "Initial gyro bias x,y,z rad/s (default: file columns or random)");
  cmd->add_option("--bias-accel", args->bias_accel, "Initial accel bias x,y,z m/s^2 (default: file columns or random)");
  cmd->add_flag("--no-images", args->no_images, "Write IMU, ground truth and calibration only");
  cmd->add_option("--threads", args->threads, "Render threads (default: all cores)");
  auto& ce = args->calib_error;
  cmd->add_flag("--no-calib-error", args->no_calib_error,
                "Write the rendered calibration exactly (default: with realistic Kalibr-size errors; none with --clean)");
  cmd->add_option("--calib-error-focal-px", ce.focal_px, "1-sigma fx, fy error, px (default 0.3)");
  cmd->add_option("--calib-error-principal-px", ce.principal_px, "1-sigma cx, cy error, px (default 0.5)");
  cmd->add_option("--calib-error-distortion-px", ce.distortion_px,
                  "RMS pixel displacement over the image that the distortion error makes, expected (default 0.1)");
  cmd->add_flag("!--calib-error-independent", ce.absorb_ray_rotation,
                "Draw the rotation errors about the true camera frames, so a principal point error adds a ray rotation "
                "(default: the frames a calibration estimates, which absorb it)");
  cmd->add_option("--calib-error-rotation-deg", ce.rotation_deg, "1-sigma cam0-IMU rotation error per axis, deg (default 0.1)");
  cmd->add_option("--calib-error-translation-mm", ce.translation_mm,
                  "1-sigma cam0-IMU translation error per axis, mm (default 1.5)");
  cmd->add_option("--calib-error-baseline-mm", ce.baseline_mm, "1-sigma cam0-cam1 translation error per axis, mm (default 0.3)");
  cmd->add_option("--calib-error-stereo-rotation-deg", ce.stereo_rotation_deg,
                  "1-sigma cam0-cam1 rotation error per axis, deg (default 0.03)");
  cmd->add_option("--time-offset-ms", args->time_offset_ms,
                  "Camera clock late against the IMU by this: the image stamped t was exposed at t - offset (default 0)");
  cmd->add_flag("--no-imu-vibration", args->no_imu_vibration,
                "IMU with white noise and bias walk only (default: plus the rotor vibration measured on real V1_01; "
                "off with --clean)");
  cmd->add_option("--frames-from", args->frames_from,
                  "Render frames at the cam0 timestamps of this EuRoC folder (a real clip, for sim-compare)");

  return [args, exposure]() -> int {
    namespace sim = crvios::sim;
    sim::SimOptions o;
    o.out_dir = args->out;
    o.trajectory_path = args->trajectory;
    if (!args->preset.empty()) o.preset = sim::parse_preset(args->preset);
    o.duration_s = args->duration;
    o.seed = args->seed;
    o.calib_dir = args->calib;
    o.noise_free = args->noise_free;
    o.mono = args->mono;
    o.write_images = !args->no_images;
    o.threads = args->threads;
    o.frames_from = args->frames_from;
    o.time_offset_s = args->time_offset_ms * 1e-3;
    if (!args->clean && !args->no_calib_error) o.calibration_error = args->calib_error;
    o.imu_vibration = !args->clean && !args->no_imu_vibration;
    if (!(args->exposure_ms > 0 && args->exposure_ms < 50)) throw crvios::InputError("--exposure-ms: expected 0 < ms < 50");
    if (args->clean) {
      o.effects.exposure_time_s = args->exposure_ms * 1e-3;
      if (!args->effects.empty()) parse_effects(args->effects, o.effects);
      else if (o.trajectory_path.empty() && o.preset == sim::Preset::Difficult) parse_effects("all", o.effects);
    } else {
      if (!args->effects.empty()) throw crvios::InputError("--effects: applies to --clean only (the default is realistic)");
      o.effects = sim::ImageEffects::realistic();
      o.sparse_texture = sim::RoomTextureOptions{};
      o.stand = sim::StandGeometry{};
      if (exposure->count() > 0) o.effects.exposure_time_s = args->exposure_ms * 1e-3;
    }
    if (o.noise_free) o.effects.sensor_noise = false;
    if (!args->bias_gyro.empty()) o.bias_gyro = parse_vector("--bias-gyro", args->bias_gyro);
    if (!args->bias_accel.empty()) o.bias_accel = parse_vector("--bias-accel", args->bias_accel);
    if (args->duration < 0) throw crvios::InputError("--duration: expected a positive number of seconds");

    const sim::SimSetup setup = sim::prepare_simulation(o);
    std::cerr << "crvios sim: " << setup.source << ", " << setup.frame_times_ns.size() << " frames, "
              << setup.imu_times_ns.size() << " IMU samples, " << setup.scene->objects().size()
              << " objects in the room\n  motion: " << sim::to_string(setup.motion) << "\n";
    if (setup.fit)
      std::fprintf(stderr, "  spline fit residual: position %.3f mm RMS (max %.3f), rotation %.4f deg RMS (max %.4f)\n",
                   setup.fit->position_rmse_m * 1e3, setup.fit->position_max_m * 1e3, setup.fit->rotation_rmse_deg,
                   setup.fit->rotation_max_deg);
    const bool tty = isatty(STDERR_FILENO) != 0;
    size_t last_report = 0;
    auto progress = [&](size_t done, size_t total, double seconds) {
      const double fps = seconds > 0 ? static_cast<double>(done) / seconds : 0;
      const double eta = fps > 0 ? static_cast<double>(total - done) / fps : 0;
      if (tty) {
        std::fprintf(stderr, "\r  rendering %zu/%zu frames, %.1f frames/s, ETA %.0f s   ", done, total, fps, eta);
        if (done == total) std::fprintf(stderr, "\n");
      } else if (done == total || done >= last_report + std::max<size_t>(1, total / 10)) {
        last_report = done;
        std::fprintf(stderr, "  rendering %zu/%zu frames, %.1f frames/s\n", done, total, fps);
      }
    };
    const sim::SimResult r = sim::write_simulation(setup, o, progress);
    if (o.write_images)
      std::fprintf(stderr, "crvios sim: wrote %zu frames (%zu images) in %.1f s (%.1f frames/s, %.1f CPU s) to %s\n",
                   r.frames, r.images, r.render_seconds, r.frames_per_second, r.cpu_seconds, o.out_dir.c_str());
    else
      std::fprintf(stderr, "crvios sim: wrote %zu IMU samples and ground truth to %s\n", r.imu_samples, o.out_dir.c_str());
    return 0;
  };
}

}  // namespace

CRVIOS_COMMAND(60, add_sim_command);
