// crvios bench [PROFILE.json] --dataset DIR [--runs N] [--realtime-runs M] [--out DIR] [--set id=value]... [--json]
//
// The speed benchmark of an estimator profile (issue 4, "Speed"). It reports
// numbers, it asserts none:
//  1. N offline runs of the profile through the host's run library
//     (run_profile, exactly what `crvios run` does); from each run's
//     frames.csv the per-frame thread-CPU times the estimator reports
//     (frontend_ns, backend_ns) and the player measures around add_frame
//     (frame_cpu_ns): median and p95 per run, then the median over runs.
//  2. The front-end's own stages (pyramids, tracking, detection): the ABI's
//     frame statistics carry only front-end and back-end totals, so the
//     shared StereoTracker (the msckf plugin's front-end) is replayed on the
//     same frames with the parameters the runs ended with, predicted with
//     the gyro as the plugin does (but without the filter's gyro bias).
//     Skipped for estimators without frontend.* parameters (--no-stages).
//  3. M runs in the real-time player (rate 1 unless the profile sets one):
//     process CPU seconds per sequence second and frames lost to lag.
// Everything lands in --out (default runs/bench-<profile>-<UTC time>):
// one run folder per run and bench.json with every number printed.
#include <crvios/core/camera/camera_model.hpp>
#include <crvios/common/frontend/stereo_tracker.hpp>
#include <crvios/common/imu/propagation.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "command.hpp"
#include "crvios/host/dataset/euroc.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/profile/profile.hpp"
#include "crvios/host/run/run.hpp"
#include "crvios/host/run/run_log.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct BenchArgs {
  std::string profile = "profiles/msckf.json";
  std::string dataset;
  std::string out;
  std::vector<std::string> sets;
  int runs = 3;
  int realtime_runs = 1;
  bool stages = true;
  bool json_out = false;
};

// Nearest rank on the sorted values (the same definition everywhere here).
double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5))];
}

// One CSV line into fields (RFC 4180 quotes, as run_log.cpp writes them).
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(field);
      field.clear();
    } else {
      field += c;
    }
  }
  out.push_back(field);
  return out;
}

// Per-frame series of one run, from its frames.csv (processed frames only).
std::map<std::string, std::vector<double>> read_frame_series(const fs::path& frames_csv) {
  std::ifstream in(frames_csv);
  if (!in) throw crvios::InputError(frames_csv.string() + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw crvios::InputError(frames_csv.string() + ": empty");
  const std::vector<std::string> header = split_csv(line);
  auto column = [&](const std::string& name) -> size_t {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw crvios::InputError(frames_csv.string() + ": no column " + name);
    return static_cast<size_t>(it - header.begin());
  };
  const size_t outcome = column("outcome"), fe = column("frontend_ns"), be = column("backend_ns"),
               frame = column("frame_cpu_ns"), det = column("features_detected"), trk = column("features_tracked");
  std::map<std::string, std::vector<double>> s;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split_csv(line);
    if (f.size() < header.size() || f[outcome] != "processed") continue;
    if (f[fe].empty() || f[be].empty() || f[frame].empty()) continue;
    s["frontend_ms"].push_back(std::stod(f[fe]) * 1e-6);
    s["backend_ms"].push_back(std::stod(f[be]) * 1e-6);
    s["frame_ms"].push_back(std::stod(f[frame]) * 1e-6);
    if (!f[det].empty() && !f[trk].empty()) s["features"].push_back(std::stod(f[det]) + std::stod(f[trk]));
  }
  return s;
}

// {"median": .., "p95": ..} of each series.
json summarize(const std::map<std::string, std::vector<double>>& series) {
  json out = json::object();
  for (const auto& [name, v] : series) out[name] = {{"median", percentile(v, 0.5)}, {"p95", percentile(v, 0.95)},
                                                    {"frames", v.size()}};
  return out;
}

// The median over runs of every per-run statistic (runs: array of summarize()).
json median_over_runs(const json& runs) {
  json out = json::object();
  if (runs.empty()) return out;
  for (const auto& [name, stat] : runs[0].items())
    for (const auto& [key, value] : stat.items()) {
      (void)value;
      std::vector<double> v;
      for (const json& r : runs)
        if (r.contains(name)) v.push_back(r[name][key].get<double>());
      out[name][key] = percentile(v, 0.5);
    }
  return out;
}

// Replays the shared stereo front-end on the dataset: per-frame stage times.
std::map<std::string, std::vector<double>> frontend_stages(const crvios::profile::Profile& profile,
                                                           const fs::path& dataset, const json& params) {
  crvios::dataset::OpenOptions oo;
  oo.cameras = profile.dataset.cameras;
  crvios::dataset::EurocDataset data = crvios::dataset::EurocDataset::open(dataset.string(), oo);
  const crvios_calibration abi = data.calibration().to_abi();
  const crvios::core::CameraModel cam0 = crvios::core::CameraModel::from_abi(abi.cameras[0]);
  std::optional<crvios::core::CameraModel> cam1;
  Eigen::Isometry3d T_c1_c0 = Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d T_i_c0 = data.calibration().T_i_c(0);
  if (abi.camera_count >= 2) {
    cam1 = crvios::core::CameraModel::from_abi(abi.cameras[1]);
    T_c1_c0 = data.calibration().T_i_c(1).inverse() * T_i_c0;
  }
  crvios::common::TrackerParams tp;
  auto get = [&](const char* id, auto& field) {
    if (params.contains(id)) field = static_cast<std::decay_t<decltype(field)>>(params[id].get<double>());
  };
  get("frontend.max_features", tp.max_features);
  get("frontend.grid_rows", tp.grid_rows);
  get("frontend.grid_cols", tp.grid_cols);
  get("frontend.image_scale", tp.image_scale);
  get("frontend.fast_threshold", tp.fast_threshold);
  crvios::common::StereoTracker tracker(cam0, cam1, T_c1_c0, tp);

  std::map<std::string, std::vector<double>> s;
  std::vector<crvios::common::ImuMeasurement> imu;
  crvios::dataset::Event e;
  int64_t t_prev = -1;
  const Eigen::Matrix3d R_i_c = T_i_c0.linear();
  while (data.next(e)) {
    if (e.kind == crvios::dataset::Event::Kind::Imu) {
      crvios::common::ImuMeasurement m;
      m.t_ns = e.imu.t_ns;
      m.gyro = e.imu.gyro_i;
      m.accel = e.imu.accel_i;
      imu.push_back(m);
      continue;
    }
    const int64_t t = e.frame.t_ns;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    if (t_prev >= 0)
      R = R_i_c.transpose() * crvios::common::integrate_gyro(imu, t_prev, t).toRotationMatrix() * R_i_c;
    tracker.process(t, e.frame.images.at(0), cam1 ? e.frame.images.at(1) : cv::Mat(), R);
    if (t_prev >= 0) {  // the first frame only detects
      const crvios::common::TrackerStats& st = tracker.stats();
      s["pyramid_ms"].push_back(static_cast<double>(st.pyramid_ns) * 1e-6);
      s["tracking_ms"].push_back(static_cast<double>(st.tracking_ns) * 1e-6);
      s["detection_ms"].push_back(static_cast<double>(st.detection_ns) * 1e-6);
      s["total_ms"].push_back(static_cast<double>(st.cpu_ns) * 1e-6);
      s["features"].push_back(st.features);
    }
    t_prev = t;
    // Keep only the samples the next prediction needs.
    const auto keep = std::lower_bound(imu.begin(), imu.end(), t - 1'000'000'000LL,
                                       [](const auto& a, int64_t x) { return a.t_ns < x; });
    imu.erase(imu.begin(), keep);
  }
  return s;
}

std::string fmt(double x, int precision = 2) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(precision) << x;
  return o.str();
}

int bench_command(const BenchArgs& args) {
  if (args.runs < 1) throw crvios::InputError("--runs must be >= 1");
  if (args.realtime_runs < 0) throw crvios::InputError("--realtime-runs must be >= 0");
  crvios::profile::Profile profile = crvios::profile::load_profile(args.profile);
  for (const auto& s : args.sets) crvios::profile::apply_override(profile, s);
  profile.output.progress = false;
  const fs::path out = args.out.empty() ? crvios::run::default_run_dir("bench-" + profile.name) : fs::path(args.out);
  fs::create_directories(out);

  json report;
  report["profile"] = profile.name;
  report["profile_file"] = args.profile;
  report["dataset"] = args.dataset;
  report["runs"] = args.runs;
  report["realtime_runs"] = args.realtime_runs;
  report["time_unit"] = "thread-CPU ms per stereo frame";

  // 1. Offline runs.
  crvios::profile::Profile offline = profile;
  offline.player.mode = crvios::profile::PlayerMode::Offline;
  json per_run = json::array();
  json params = json::object();
  for (int k = 0; k < args.runs; ++k) {
    std::cerr << "bench: offline run " << k + 1 << "/" << args.runs << "\n";
    crvios::run::RunOptions o;
    o.dataset = args.dataset;
    o.out_dir = out / ("offline-" + std::to_string(k + 1));
    o.progress = false;
    const crvios::run::RunResult r = crvios::run::run_profile(offline, o);
    json stats = summarize(read_frame_series(r.out_dir / "frames.csv"));
    if (r.summary.contains("ate_trans_rmse_m")) stats["ate_trans_rmse_m"] = {{"value", r.summary["ate_trans_rmse_m"]}};
    stats["estimator_cpu_seconds"] = {{"value", r.summary["estimator_cpu_seconds"]}};
    per_run.push_back(stats);
    params = r.summary["parameters_final"];
  }
  report["offline"] = {{"per_run", per_run}, {"median_over_runs", median_over_runs(per_run)}};
  report["parameters"] = params;

  // 2. Front-end stages.
  const bool has_frontend = params.contains("frontend.max_features");
  if (args.stages && has_frontend) {
    json stage_runs = json::array();
    for (int k = 0; k < args.runs; ++k) {
      std::cerr << "bench: front-end stages " << k + 1 << "/" << args.runs << "\n";
      stage_runs.push_back(summarize(frontend_stages(profile, args.dataset, params)));
    }
    report["frontend_stages"] = {{"per_run", stage_runs}, {"median_over_runs", median_over_runs(stage_runs)}};
  }

  // 3. Real-time runs.
  crvios::profile::Profile realtime = profile;
  if (realtime.player.mode != crvios::profile::PlayerMode::Realtime) {
    realtime.player.mode = crvios::profile::PlayerMode::Realtime;
    realtime.player.rate = 1.0;
  }
  json rt_runs = json::array();
  for (int k = 0; k < args.realtime_runs; ++k) {
    std::cerr << "bench: real-time run " << k + 1 << "/" << args.realtime_runs << " (takes the sequence's length)\n";
    crvios::run::RunOptions o;
    o.dataset = args.dataset;
    o.out_dir = out / ("realtime-" + std::to_string(k + 1));
    o.progress = false;
    const crvios::run::RunResult r = crvios::run::run_profile(realtime, o);
    const auto& s = r.summary;
    rt_runs.push_back({{"cpu_seconds", {{"value", s["cpu_seconds"]}}},
                       {"sequence_seconds", {{"value", s["sequence_seconds"]}}},
                       {"cpu_usage_percent", {{"value", s["cpu_usage_percent"]}}},
                       {"frames_total", {{"value", s["frames_total"]}}},
                       {"frames_lost_lag", {{"value", s["frames_lost_lag"]}}}});
  }
  if (args.realtime_runs > 0)
    report["realtime"] = {{"rate", realtime.player.rate},
                          {"queue_size", realtime.player.queue_size},
                          {"per_run", rt_runs},
                          {"median_over_runs", median_over_runs(rt_runs)}};
  crvios::run::write_file_atomically(out / "bench.json", report.dump(2) + "\n");

  if (args.json_out) {
    std::cout << report.dump(2) << "\n";
    return 0;
  }
  const json& off = report["offline"]["median_over_runs"];
  std::cout << "bench: " << profile.name << " on " << args.dataset << ", median over " << args.runs
            << " run(s) of the per-run median / p95, thread-CPU ms per stereo frame\n";
  auto line = [](const std::string& stage, const json& j) {
    std::cout << "  " << std::left << std::setw(22) << stage << std::right << std::setw(8)
              << fmt(j["median"].get<double>(), 3) << std::setw(9) << fmt(j["p95"].get<double>(), 3) << "\n";
  };
  std::cout << "  " << std::left << std::setw(22) << "stage" << std::right << std::setw(8) << "median" << std::setw(9)
            << "p95" << "\n";
  if (report.contains("frontend_stages")) {
    const json& fs_ = report["frontend_stages"]["median_over_runs"];
    line("front-end pyramid", fs_["pyramid_ms"]);
    line("front-end tracking", fs_["tracking_ms"]);
    line("front-end detection", fs_["detection_ms"]);
    line("front-end (replayed)", fs_["total_ms"]);
  }
  line("front-end", off["frontend_ms"]);
  line("back-end / filter", off["backend_ms"]);
  line("whole frame", off["frame_ms"]);
  std::cout << "  features per frame: median " << fmt(off["features"]["median"].get<double>(), 0) << ", frames "
            << off["frame_ms"]["frames"].get<double>() << "\n";
  if (off.contains("ate_trans_rmse_m"))
    std::cout << "  ATE (posyaw): " << fmt(off["ate_trans_rmse_m"]["value"].get<double>(), 3) << " m\n";
  if (report.contains("realtime")) {
    const json& rt = report["realtime"]["median_over_runs"];
    std::cout << "real time (rate " << realtime.player.rate << ", queue " << realtime.player.queue_size << "), median over "
              << args.realtime_runs << " run(s): cpu " << fmt(rt["cpu_seconds"]["value"].get<double>()) << " s / "
              << fmt(rt["sequence_seconds"]["value"].get<double>()) << " s of sequence = "
              << fmt(rt["cpu_usage_percent"]["value"].get<double>(), 1) << " %, frames lost to lag "
              << rt["frames_lost_lag"]["value"].get<double>() << " of " << rt["frames_total"]["value"].get<double>()
              << "\n";
  }
  std::cout << "bench folder: " << out.string() << "\n";
  return 0;
}

}  // namespace

CRVIOS_COMMAND(35, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* sub = app.add_subcommand("bench", "Speed benchmark: per-stage CPU time per frame, CPU usage in real time");
  sub->add_option("profile", args->profile, "Profile JSON file")->capture_default_str();
  sub->add_option("--dataset", args->dataset, "Dataset folder (holding mav0/)")->required();
  sub->add_option("--out", args->out, "Bench folder (default runs/bench-<profile-name>-<UTC time>)");
  sub->add_option("--runs", args->runs, "Offline runs (the median over runs is reported)")->capture_default_str();
  sub->add_option("--realtime-runs", args->realtime_runs, "Runs in the real-time player (0: none)")
      ->capture_default_str();
  sub->add_option("--set", args->sets, "Override a parameter: id=value (as crvios run); repeatable");
  sub->add_flag("!--no-stages", args->stages, "Do not replay the front-end for its per-stage times");
  sub->add_flag("--json", args->json_out, "Print bench.json instead of the table");
  return [args] { return bench_command(*args); };
});
