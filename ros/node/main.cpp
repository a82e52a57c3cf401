// crvios_ros: the host's player on live ROS topics.
//   crvios_ros PROFILE.json --calib FILE|DIR [--imu imu.yaml] [--out DIR]
//              [--world-frame world] [--imu-frame imu] [ROS remappings]
// Subscribes to the profile's dataset.topics (stereo pairs synchronized by
// stamp), plays the profile's estimator and policies through the same
// player as `crvios run`, and publishes ~odometry (nav_msgs/Odometry), TF
// world -> imu and ~diagnostics (the CRVIOS decisions). The run folder
// (default runs/<profile>-ros-<UTC time>) gets frames.csv, trajectory.tum
// and log.txt as a `crvios run` does, latency.csv, and summary.json at the
// end (ctrl-C or rosnode kill).
#include "crvios/host/dataset/euroc.hpp"
#include "crvios/host/dataset/kalibr.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/profile/profile.hpp"
#include "crvios/host/resources/monitor.hpp"
#include "crvios/host/run/player_setup.hpp"
#include "crvios/host/run/run.hpp"
#include "crvios/host/run/run_log.hpp"
#include "node/live_source.hpp"
#include "node/node_observer.hpp"

#include <message_filters/subscriber.h>
#include <message_filters/time_synchronizer.h>
#include <nlohmann/json.hpp>
#include <ros/ros.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <thread>

namespace fs = std::filesystem;
using namespace crvios;

namespace {

struct Args {
  std::string profile, calib, imu, out, world = "world", imu_frame = "imu";
};

Args parse(int argc, char** argv) {
  Args a;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw InputError(arg + ": expected a value");
      return argv[++i];
    };
    if (arg == "--calib") a.calib = value();
    else if (arg == "--imu") a.imu = value();
    else if (arg == "--out") a.out = value();
    else if (arg == "--world-frame") a.world = value();
    else if (arg == "--imu-frame") a.imu_frame = value();
    else if (arg.rfind("--", 0) == 0) throw InputError(arg + ": unknown option (see the top of ros/node/main.cpp)");
    else positional.push_back(arg);
  }
  if (positional.size() != 1 || a.calib.empty())
    throw InputError("usage: crvios_ros PROFILE.json --calib camchain-imucam.yaml|SENSOR_YAML_DIR [--imu imu.yaml] "
                     "[--out DIR] [--world-frame world] [--imu-frame imu]");
  a.profile = positional.front();
  return a;
}

/// The calibration as `crvios run --calib` reads it for a bag.
Calibration read_calibration(const Args& a, int cameras, std::vector<std::string>& notes) {
  dataset::SequenceParts parts;
  parts.name = "crvios_ros";
  parts.options.cameras = cameras;
  std::error_code ec;
  if (fs::is_directory(a.calib, ec)) parts.options.calibration_dir = a.calib;
  else parts.options.kalibr_camchain = a.calib;
  parts.options.kalibr_imu = a.imu;
  dataset::read_sequence_calibration("", parts);
  notes = parts.warnings;
  // The camera rate of a Kalibr camchain comes from the stamps, which a
  // live node has not seen: the policies get the EuRoC rate until then.
  if (parts.rate_from_stamps)
    for (CameraCalibration& cam : parts.calibration.cameras) cam.rate_hz = 20.0;
  if (parts.camera_time_shift_ns != 0)
    notes.push_back("timeshift_cam_imu " + std::to_string(parts.camera_time_shift_ns) +
                    " ns is not applied to live stamps");
  return parts.calibration;
}

/// The image callbacks (message_filters takes member functions).
struct Feed {
  ros_node::LiveSource& source;
  void stereo(const sensor_msgs::ImageConstPtr& cam0, const sensor_msgs::ImageConstPtr& cam1) {
    source.add_frame({cam0.get(), cam1.get()});
  }
  void mono(const sensor_msgs::ImageConstPtr& cam0) { source.add_frame({cam0.get()}); }
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t k = static_cast<size_t>(std::min<double>(static_cast<double>(v.size() - 1), q * static_cast<double>(v.size() - 1) + 0.5));
  return v[k];
}

int run_node(int argc, char** argv) {
  const Args args = parse(argc, argv);
  const profile::Profile profile = profile::load_profile(args.profile);
  std::vector<std::string> notes;
  const Calibration calibration = read_calibration(args, profile.dataset.cameras, notes);
  const crvios_calibration abi = calibration.to_abi();

  plugin_host::PluginRegistry registry = run::make_registry(profile);
  run::ProfilePlugins plugins = run::create_profile_plugins_or_throw(profile, registry, abi);
  std::unique_ptr<resources::ResourceMonitor> monitor = resources::ResourceMonitor::create(profile.resources);

  const fs::path out = args.out.empty() ? run::default_run_dir(profile.name + "-ros") : fs::path(args.out);
  fs::create_directories(out);
  run::write_file_atomically(out / "profile.json", profile.resolved().dump(2) + "\n");
  run::RunLog log(out);
  for (const std::string& n : notes) log.on_message("calibration: " + n);

  ros::NodeHandle nh;
  ros::NodeHandle private_nh("~");
  ros_node::LiveSource source;
  ros_node::NodeObserver publisher(private_nh, source, {args.world, args.imu_frame});
  // The run log first, then the topics: both on the player's thread.
  struct Both : run::PlayerObserver {
    run::PlayerObserver* a;
    run::PlayerObserver* b;
    Both(run::PlayerObserver* x, run::PlayerObserver* y) : a(x), b(y) {}
    void on_start(const std::vector<std::string>& ids) override { a->on_start(ids), b->on_start(ids); }
    void on_frame(const run::FrameRecord& r) override { a->on_frame(r), b->on_frame(r); }
    void on_pose(const crvios_state& s) override { a->on_pose(s), b->on_pose(s); }
    void on_message(const std::string& m) override { a->on_message(m), b->on_message(m); }
  } observer(&log, &publisher);

  const auto& topics = profile.dataset.topics;
  ros::Subscriber imu_sub =
      nh.subscribe<sensor_msgs::Imu>(topics.imu, 2000,
                                     boost::function<void(const sensor_msgs::ImuConstPtr&)>(
                                         [&](const sensor_msgs::ImuConstPtr& m) { source.add_imu(*m); }),
                                     ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  Feed feed{source};
  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  message_filters::Subscriber<sensor_msgs::Image> cam0(nh, topics.cam0, 20, hints);
  message_filters::Subscriber<sensor_msgs::Image> cam1;
  using Sync = message_filters::TimeSynchronizer<sensor_msgs::Image, sensor_msgs::Image>;
  std::unique_ptr<Sync> sync;
  if (profile.dataset.cameras == 2) {
    // Exact stamps: EuRoC's cameras are triggered together.
    cam1.subscribe(nh, topics.cam1, 20, hints);
    sync = std::make_unique<Sync>(cam0, cam1, 20);
    sync->registerCallback(&Feed::stereo, &feed);
  } else {
    cam0.registerCallback(&Feed::mono, &feed);
  }
  ROS_INFO("crvios_ros: profile %s, estimator %s, %zu policies; topics %s%s%s, %s; run folder %s",
           profile.name.c_str(), profile.estimator.plugin.c_str(), profile.policies.size(), topics.cam0.c_str(),
           profile.dataset.cameras == 2 ? " + " : "", profile.dataset.cameras == 2 ? topics.cam1.c_str() : "",
           topics.imu.c_str(), out.string().c_str());

  // Callbacks on their own threads; the player on this one until shutdown.
  ros::AsyncSpinner spinner(2);
  spinner.start();
  std::thread closer([&] {
    ros::waitForShutdown();
    source.close();
  });
  run::Player player(plugins.estimator, plugins.policies, monitor.get(),
                     run::make_player_config(profile, calibration.cameras.front().rate_hz, registry, abi), &observer);
  run::PlayerStats stats;
  try {
    stats = player.run(source);
  } catch (...) {
    ros::shutdown();
    closer.join();
    throw;
  }
  ros::shutdown();
  closer.join();

  const ros_node::LiveSource::Counts c = source.counts();
  if (!source.first_bad_image().empty())
    log.on_message("images not read: " + std::to_string(c.frames_bad_image) + ", first: " + source.first_bad_image());
  const std::vector<double>& lat = publisher.latencies_ms();
  {
    run::LineFile latency(out / "latency.csv");
    latency.write_line("latency_ms");
    for (double ms : lat) latency.write_line(std::to_string(ms));
  }
  nlohmann::json summary;
  summary["profile"] = profile.name;
  summary["estimator"] = profile.estimator.plugin;
  // The live source's counts, then the player's (named as in a crvios run's summary).
  const std::pair<const char*, size_t> counts[] = {
      {"frames_received", c.frames_in},          {"frames_late", c.frames_late},
      {"frames_bad_image", c.frames_bad_image},  {"imu_received", c.imu_in},
      {"imu_late", c.imu_late},                  {"imu_discarded_waiting", c.imu_discarded},
      {"frames_total", stats.frames_total},      {"frames_processed", stats.frames_processed},
      {"frames_dropped_policy", stats.frames_dropped_policy}, {"frames_lost_lag", stats.frames_lost_lag},
      {"frames_failed", stats.frames_failed},    {"poses_published", lat.size()}};
  for (const auto& [key, value] : counts) summary[key] = value;
  summary["latency_ms_median"] = percentile(lat, 0.5);
  summary["latency_ms_p95"] = percentile(lat, 0.95);
  summary["latency_ms_max"] = lat.empty() ? 0.0 : *std::max_element(lat.begin(), lat.end());
  run::write_file_atomically(out / "summary.json", summary.dump(2) + "\n");
  std::cout << "crvios_ros: " << stats.frames_total << " frames (" << stats.frames_processed << " processed, "
            << stats.frames_dropped_policy << " dropped, " << stats.frames_lost_lag << " lost), " << lat.size()
            << " odometry messages; latency image -> odometry median " << percentile(lat, 0.5) << " ms, p95 "
            << percentile(lat, 0.95) << " ms; " << out.string() << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "crvios_ros");
  try {
    return run_node(argc, argv);
  } catch (const InputError& e) {
    std::cerr << "crvios_ros: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "crvios_ros: " << e.what() << "\n";
    return 1;
  }
}
