#include "crvios/host/sim/simulator.hpp"

#include "crvios/host/dataset/euroc.hpp"
#include "crvios/host/dataset/euroc_writer.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/sim/ground_truth_input.hpp"
#include "crvios/host/sim/rng.hpp"
#include "dataset/sensor_yaml.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

namespace crvios::sim {

namespace fs = std::filesystem;

namespace {

/// Wall time of a preset's trajectory time 0 (2020-09-13): any fixed
/// epoch-like value keeps the files deterministic.
constexpr int64_t kPresetOriginNs = 1'600'000'000'000'000'000;

std::vector<int64_t> sample_times(int64_t origin_ns, int64_t first_offset_ns, double duration_s, double rate_hz) {
  const auto period = static_cast<int64_t>(std::llround(1e9 / rate_hz));
  const auto span = static_cast<int64_t>(std::llround(duration_s * 1e9));
  std::vector<int64_t> t;
  for (int64_t k = 0; k * period <= span; ++k) t.push_back(origin_ns + first_offset_ns + k * period);
  return t;
}

std::vector<Eigen::Vector3d> sample_path(const core::Trajectory& trajectory, double dt) {
  std::vector<Eigen::Vector3d> path;
  for (double t = trajectory.t_begin(); t <= trajectory.t_end(); t += dt) path.push_back(trajectory.position(t));
  return path;
}

nlohmann::json to_json(const MotionStats& s) {
  auto dist = [](const Distribution& d) {
    return nlohmann::json{{"mean", d.mean}, {"median", d.median}, {"p95", d.p95}, {"max", d.max}};
  };
  return {{"duration_s", s.duration_s},         {"length_m", s.length_m},
          {"speed_m_s", dist(s.speed)},         {"angular_rate_rad_s", dist(s.angular_rate)},
          {"acceleration_m_s2", dist(s.acceleration)}, {"stationary_start_s", s.stationary_start_s}};
}

nlohmann::json vec(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

}  // namespace

Calibration read_calibration_folder(const std::string& dir, bool mono) {
  fs::path base(dir);
  if (!fs::is_directory(base)) throw InputError("--calib " + dir + ": not a folder");
  if (fs::is_directory(base / "mav0")) base /= "mav0";
  Calibration c;
  for (int k = 0; k < (mono ? 1 : 2); ++k) {
    const std::string name = "cam" + std::to_string(k);
    const fs::path yaml = base / name / "sensor.yaml";
    if (!fs::exists(yaml)) throw InputError("--calib " + dir + ": missing " + yaml.string());
    c.cameras.push_back(dataset::detail::read_camera_yaml(yaml.string(), name));
  }
  const fs::path imu = base / "imu0" / "sensor.yaml";
  if (!fs::exists(imu)) throw InputError("--calib " + dir + ": missing " + imu.string());
  c.imu = dataset::detail::read_imu_yaml(imu.string());
  return c;
}

Eigen::AlignedBox3d room_around(const std::vector<Eigen::Vector3d>& path) {
  Eigen::AlignedBox3d box;
  for (const auto& p : path) box.extend(p);
  const Eigen::Vector3d c = box.center();
  const double sx = std::max(8.0, box.sizes().x() + 3.0), sy = std::max(8.0, box.sizes().y() + 3.0);
  const double floor = std::min(0.0, box.min().z() - 0.8);
  const double ceiling = std::max(floor + 4.0, box.max().z() + 1.2);
  return Eigen::AlignedBox3d(Eigen::Vector3d(c.x() - sx / 2, c.y() - sy / 2, floor),
                             Eigen::Vector3d(c.x() + sx / 2, c.y() + sy / 2, ceiling));
}

SimSetup prepare_simulation(const SimOptions& options) {
  if (options.out_dir.empty()) throw InputError("--out: an output folder is required");
  SimSetup s;
  s.calibration = options.calib_dir.empty() ? Calibration::euroc() : read_calibration_folder(options.calib_dir, options.mono);
  if (options.mono && s.calibration.cameras.size() > 1) s.calibration.cameras.resize(1);
  if (s.calibration.cameras.empty()) throw InputError("the calibration has no camera");
  s.written_calibration = perturb_calibration(s.calibration, options.calibration_error, options.seed);

  Eigen::AlignedBox3d room;
  std::optional<Eigen::Vector3d> file_bg, file_ba;
  double data_span = 0;
  if (!options.trajectory_path.empty()) {
    const GroundTruthInput input = read_ground_truth_input(options.trajectory_path);
    core::FitReport report;
    s.trajectory = fit_ground_truth(input, options.fit, &report);
    s.fit = report;
    s.origin_ns = input.t_ns.front();
    s.source = options.trajectory_path;
    file_bg = input.bias_gyro;
    file_ba = input.bias_accel;
    room = room_around(input.p_w_b);
    data_span = static_cast<double>(input.t_ns.back() - input.t_ns.front()) * 1e-9;
  } else {
    // An 8 x 8 x 4 m room like the Vicon rooms; flight 1.5 m from the walls.
    room = Eigen::AlignedBox3d(Eigen::Vector3d(-4, -4, 0), Eigen::Vector3d(4, 4, 4));
    const Eigen::AlignedBox3d volume(Eigen::Vector3d(-2.5, -2.5, 0.8), Eigen::Vector3d(2.5, 2.5, 2.4));
    const double duration = options.duration_s > 0 ? options.duration_s : 60.0;
    if (!(duration > options.stationary_s))
      throw InputError("--duration " + std::to_string(duration) + " s: must exceed the " +
                       std::to_string(options.stationary_s) + " s at rest that a preset starts with");
    s.trajectory = make_preset_trajectory(options.preset, duration - options.stationary_s, options.stationary_s, volume,
                                          s.calibration.cameras[0].T_b_c, options.seed);
    s.origin_ns = kPresetOriginNs;
    s.source = "preset " + to_string(options.preset);
  }
  double available = s.trajectory.t_end() - s.trajectory.t_begin() - 1e-6;
  if (data_span > 0) available = std::min(available, data_span);
  double duration = options.duration_s > 0 ? options.duration_s : available;
  if (duration > available) {
    if (!options.trajectory_path.empty())
      throw InputError("--duration " + std::to_string(options.duration_s) + " s: " + options.trajectory_path +
                       " covers only " + std::to_string(available) + " s");
    duration = available;
  }
  const auto first_ns = static_cast<int64_t>(std::ceil(s.trajectory.t_begin() * 1e9));
  s.imu_times_ns = sample_times(s.origin_ns, first_ns, duration, s.calibration.imu.rate_hz);
  s.frame_times_ns = sample_times(s.origin_ns, first_ns, duration, s.calibration.cameras[0].rate_hz);
  if (!options.frames_from.empty()) {
    dataset::OpenOptions mono;
    mono.cameras = 1;
    // Frames before or after the trajectory see its end pose (a real clip
    // may start before its ground truth while the rig is still at rest).
    s.frame_times_ns = dataset::EurocDataset::open(options.frames_from, mono).frame_times_ns();
    if (s.frame_times_ns.empty()) throw InputError("--frames-from " + options.frames_from + ": no cam0 frame");
  }
  s.motion = measure_motion(s.trajectory, s.time_of(s.imu_times_ns.front()), s.time_of(s.imu_times_ns.back()));

  // The room must hold the rig with a margin; a file outside a sane room
  // would render nonsense.
  const std::vector<Eigen::Vector3d> path = sample_path(s.trajectory, 0.05);
  for (const auto& p : path)
    if (room.exteriorDistance(p) > 0 || (p - room.min()).minCoeff() < 0.5 || (room.max() - p).minCoeff() < 0.5)
      throw InputError(s.source + ": the trajectory leaves the simulated room's 0.5 m margin");
  auto objects = place_objects(room, path, 0.9, options.objects, options.seed);
  // Last, so that every other face keeps the texture seed it had.
  if (options.stand && s.motion.stationary_start_s >= 0.5) {
    const core::BodyState b0 = s.trajectory.state(s.time_of(s.imu_times_ns.front()));
    const Eigen::Vector3d axis_w = b0.q_w_b * (s.calibration.cameras[0].T_b_c.rotation() * Eigen::Vector3d::UnitZ());
    if (const auto stand = start_stand(room, path, b0.p_w_b, Eigen::Vector3d(axis_w.x(), axis_w.y(), 0), *options.stand)) {
      objects.erase(std::remove_if(objects.begin(), objects.end(),
                                   [&](const Eigen::AlignedBox3d& b) { return b.intersects(*stand); }),
                    objects.end());
      objects.push_back(*stand);
      s.stand = stand;
    }
  }
  s.scene = std::make_unique<Scene>(Scene::textured(room, objects, options.seed, 0.004,
                                                    options.sparse_texture ? &*options.sparse_texture : nullptr));

  ImuNoiseOptions& n = s.imu_noise;
  n.seed = options.seed;
  n.white_noise = n.bias_random_walk = !options.noise_free;
  if (options.imu_vibration && !options.noise_free) {
    n.gyro_vibration = realistic_gyro_vibration();
    n.accel_vibration = realistic_accel_vibration();
    n.vibration_onset_s = vibration_onset_for(s.motion.stationary_start_s);
  }
  Rng bias_rng(stream_id(options.seed, 0xB1A5u));
  // One draw per statement: the order of a call's arguments is unspecified
  // (GCC and clang differ), and a seed must give the same sequence under any
  // compiler. Last component first, the order GCC used, so that sequences
  // rendered before stay what they were.
  const auto draw3 = [&bias_rng](double sigma) {
    const double z = bias_rng.gaussian(), y = bias_rng.gaussian(), x = bias_rng.gaussian();
    return Eigen::Vector3d(sigma * x, sigma * y, sigma * z);
  };
  const Eigen::Vector3d random_bg = draw3(0.01);
  const Eigen::Vector3d random_ba = draw3(0.05);
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  n.bias_gyro0 = options.bias_gyro ? *options.bias_gyro : options.noise_free ? zero : file_bg ? *file_bg : random_bg;
  n.bias_accel0 = options.bias_accel ? *options.bias_accel : options.noise_free ? zero : file_ba ? *file_ba : random_ba;
  return s;
}

SimResult write_simulation(const SimSetup& setup, const SimOptions& options, const ProgressFn& progress) {
  const size_t cams = setup.calibration.cameras.size();
  const dataset::EurocLayout layout = dataset::create_euroc_layout(options.out_dir, static_cast<int>(cams), true);
  dataset::write_calibration(layout, setup.written_calibration, true);
  SimResult result;

  // IMU and ground truth (cheap; written first so a long render that is
  // killed still leaves them complete).
  const std::vector<ImuRecord> imu =
      simulate_imu(setup.trajectory, setup.calibration.imu, setup.imu_times_ns, setup.origin_ns, setup.imu_noise);
  {
    dataset::ImuCsvWriter imu_csv(layout.imu_dir());
    dataset::GroundTruthCsvWriter gt_csv(layout.groundtruth_dir());
    for (const ImuRecord& r : imu) {
      imu_csv.add(dataset::ImuSample{r.t_ns, r.gyro_i, r.accel_i});
      const core::BodyState b = setup.trajectory.state(setup.time_of(r.t_ns));
      dataset::GroundTruthSample g;
      g.t_ns = r.t_ns;
      g.p_w_i = b.p_w_b;
      g.q_w_i = b.q_w_b;
      g.v_w_i = b.v_w_b;
      g.bias_gyro = r.bias_gyro;
      g.bias_accel = r.bias_accel;
      gt_csv.add(g);
    }
    imu_csv.close();
    gt_csv.close();
  }
  result.imu_samples = imu.size();

  std::vector<dataset::CameraCsvWriter> cam_csv;
  for (size_t k = 0; k < cams; ++k) {
    cam_csv.emplace_back(layout.cam_dir(static_cast<int>(k)));
    if (options.write_images)
      for (int64_t t : setup.frame_times_ns) cam_csv.back().add(t);
    cam_csv.back().close();
  }

  {
    nlohmann::json info;
    info["generator"] = "crvios sim";
    info["source"] = setup.source;
    info["seed"] = options.seed;
    info["frames"] = setup.frame_times_ns.size();
    info["imu_samples"] = imu.size();
    info["motion"] = to_json(setup.motion);
    if (setup.fit)
      info["fit_residual"] = {{"position_rmse_m", setup.fit->position_rmse_m},
                              {"position_max_m", setup.fit->position_max_m},
                              {"rotation_rmse_deg", setup.fit->rotation_rmse_deg},
                              {"rotation_max_deg", setup.fit->rotation_max_deg}};
    info["room"] = {{"min", vec(setup.scene->room().min())}, {"max", vec(setup.scene->room().max())}};
    nlohmann::json objects = nlohmann::json::array();
    for (const auto& b : setup.scene->objects()) objects.push_back({{"min", vec(b.min())}, {"max", vec(b.max())}});
    info["objects"] = objects;
    info["start_stand"] = setup.stand ? nlohmann::json{{"min", vec(setup.stand->min())}, {"max", vec(setup.stand->max())}}
                                      : nlohmann::json(nullptr);
    const ImageEffects& fx = options.effects;
    info["effects"] = {{"motion_blur", fx.motion_blur},
                       {"velocity_blur", fx.velocity_blur},
                       {"exposure_changes", fx.exposure_changes},
                       {"exposure_steps", fx.exposure_steps},
                       {"auto_exposure", fx.auto_exposure},
                       {"ae_target_mean", fx.ae_target_mean},
                       {"cam1_sensitivity", fx.cam1_sensitivity},
                       {"sensor_noise", fx.sensor_noise},
                       {"exposure_time_s", fx.exposure_time_s},
                       {"read_noise_dn", fx.read_noise_dn},
                       {"shot_noise_dn_per_dn", fx.shot_noise_dn_per_dn},
                       {"lighting", fx.lighting},
                       {"vignetting", fx.vignetting},
                       {"optics_blur_px", fx.optics_blur_px},
                       {"texture", options.sparse_texture ? "sparse" : "dense"}};
    info["calibration_truth"] = calibration_error_json(setup.calibration, setup.written_calibration);
    info["time_offset_s"] = options.time_offset_s;
    info["kalibr_timeshift_cam_imu_s"] = -options.time_offset_s;
    info["imu_noise"] = {{"white_noise", setup.imu_noise.white_noise},
                         {"vibration", !setup.imu_noise.gyro_vibration.empty()},
                         {"vibration_onset_s", setup.imu_noise.vibration_onset_s},
                         {"bias_random_walk", setup.imu_noise.bias_random_walk},
                         {"initial_bias_gyro", vec(setup.imu_noise.bias_gyro0)},
                         {"initial_bias_accel", vec(setup.imu_noise.bias_accel0)}};
    std::ofstream(fs::path(options.out_dir) / "sim.json") << info.dump(2) << "\n";
  }
  if (!options.write_images) return result;

  const FrameRenderer renderer(*setup.scene, setup.calibration, setup.trajectory, options.effects, options.seed);
  const size_t total = setup.frame_times_ns.size();
  std::atomic<size_t> next{0}, done{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  // Huffman-only deflate: the textured images barely compress with LZ77,
  // and this is ~1.5x faster than level 1 with smaller files (measured).
  const std::vector<int> png_params = {cv::IMWRITE_PNG_COMPRESSION, 1, cv::IMWRITE_PNG_STRATEGY,
                                       cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY};
  auto worker = [&] {
    try {
      for (size_t i = next++; i < total && !failed; i = next++) {
        const int64_t t_ns = setup.frame_times_ns[i];
        for (size_t k = 0; k < cams; ++k) {
          const cv::Mat image = renderer.render(k, setup.time_of(t_ns) - options.time_offset_s, i);
          const std::string path = cam_csv[k].image_path(t_ns);
          if (!cv::imwrite(path, image, png_params)) throw InputError(path + ": cannot write the image");
        }
        ++done;
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  };
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const unsigned n_threads = options.threads > 0 ? static_cast<unsigned>(options.threads) : hw;
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  std::vector<std::thread> pool;
  for (unsigned k = 0; k < n_threads; ++k) pool.emplace_back(worker);
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  while (done < total && !failed) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    if (progress) progress(done, total, elapsed());
  }
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  result.render_seconds = elapsed();
  result.cpu_seconds = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  result.frames = total;
  result.images = total * cams;
  result.frames_per_second = result.render_seconds > 0 ? static_cast<double>(total) / result.render_seconds : 0;
  if (progress) progress(total, total, result.render_seconds);
  return result;
}

}  // namespace crvios::sim
