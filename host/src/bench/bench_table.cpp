#include <algorithm>
#include <iomanip>
#include <sstream>

#include "crvios/host/bench/bench.hpp"

namespace crvios::bench {

using nlohmann::json;

namespace {

std::string fixed(double x, int precision) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(precision) << x;
  return o.str();
}

double number(const json& j, const char* name, const char* key) { return j.at(name).at(key).get<double>(); }

}  // namespace

std::string bench_table(const json& report) {
  std::ostringstream t;
  const json& off = report.at("offline").at("median_over_runs");
  const json& stages = report.at("stages");
  const bool have_stages = stages.contains("median_over_runs");
  size_t width = 22;
  if (have_stages)
    for (const auto& name : stages.at("names")) width = std::max(width, name.get<std::string>().size() + 2);
  auto line = [&](const std::string& label, const json& row) {
    t << "  " << std::left << std::setw(static_cast<int>(width)) << label << std::right << std::setw(8)
      << fixed(row.at("median").get<double>(), 3) << std::setw(9) << fixed(row.at("p95").get<double>(), 3) << "\n";
  };
  auto total = [&](const std::string& label, const char* key) {
    if (off.contains(key))
      line(label, off.at(key));
    else
      t << "  " << std::left << std::setw(static_cast<int>(width)) << label << "  not reported by the estimator\n";
  };

  t << "bench: " << report.at("profile").get<std::string>() << " (" << report.at("estimator").get<std::string>()
    << ") on " << report.at("dataset").get<std::string>() << ", median over " << report.at("runs")
    << " run(s) of the per-run median / p95, thread-CPU ms per stereo frame\n";
  t << "  " << std::left << std::setw(static_cast<int>(width)) << "stage" << std::right << std::setw(8) << "median"
    << std::setw(9) << "p95" << "\n";
  if (have_stages) {
    const json& st = stages.at("median_over_runs");
    for (const auto& name : stages.at("names"))
      if (st.contains(name.get<std::string>())) line(name.get<std::string>(), st.at(name.get<std::string>()));
    total("(in no stage)", "unattributed_ms");
  } else if (stages.contains("note")) {
    t << "  " << stages.at("note").get<std::string>() << "\n";
  }
  total("front-end total", "frontend_ms");
  total("back-end total", "backend_ms");
  total("whole frame", "frame_ms");
  if (off.contains("backend_frame_ms") && off.contains("frame_ms") &&
      number(off, "backend_frame_ms", "frames") < number(off, "frame_ms", "frames")) {
    line("whole frame, back-end ran", off.at("backend_frame_ms"));
    t << "  frames the back-end ran on: " << number(off, "backend_frame_ms", "frames") << " of "
      << number(off, "frame_ms", "frames") << "\n";
  }
  if (off.contains("frame_ms") && off.at("frame_ms").contains("mean"))
    t << "  mean per frame: " << fixed(number(off, "frame_ms", "mean"), 3) << " ms\n";
  if (off.contains("features"))
    t << "  features per frame: median " << fixed(number(off, "features", "median"), 0) << "\n";
  if (off.contains("frame_ms")) t << "  frames processed: " << number(off, "frame_ms", "frames") << "\n";
  if (off.contains("ate_trans_rmse_m"))
    t << "  ATE (posyaw): " << fixed(number(off, "ate_trans_rmse_m", "value"), 3) << " m\n";
  if (report.contains("realtime")) {
    const json& rt = report.at("realtime");
    const json& m = rt.at("median_over_runs");
    t << "real time (rate " << rt.at("rate").get<double>() << ", queue " << rt.at("queue_size") << "), median over "
      << report.at("realtime_runs") << " run(s): cpu " << fixed(number(m, "cpu_seconds", "value"), 2) << " s / "
      << fixed(number(m, "sequence_seconds", "value"), 2) << " s of sequence = "
      << fixed(number(m, "cpu_usage_percent", "value"), 1) << " %, frames lost to lag "
      << number(m, "frames_lost_lag", "value") << " of " << number(m, "frames_total", "value") << "\n";
    if (m.contains("pose_latency_ms") && m.at("pose_latency_ms").contains("p99_ms"))
      t << "  pose latency (arrival to pose): p50 " << fixed(number(m, "pose_latency_ms", "p50_ms"), 1) << " ms, p99 "
        << fixed(number(m, "pose_latency_ms", "p99_ms"), 1) << " ms, max "
        << fixed(number(m, "pose_latency_ms", "max_ms"), 1) << " ms\n";
  }
  t << "bench folder: " << report.at("folder").get<std::string>() << "\n";
  return t.str();
}

}  // namespace crvios::bench
