#include "crvios/test_support/runs.hpp"

#include <crvios/host/eval/trajectory.hpp>
#include <crvios/host/profile/profile.hpp>

#include <algorithm>
#include <limits>

#include <fstream>
#include <stdexcept>

namespace crvios::test_support {

namespace fs = std::filesystem;

run::RunResult run_profile_text(const std::string& profile_json, run::RunOptions options) {
  const profile::Profile profile = profile::parse_profile_text(profile_json, "test profile", fs::current_path());
  options.progress = false;
  fs::remove_all(options.out_dir);
  return run::run_profile(profile, options);
}

run::RunResult run_profile_text(const std::string& profile_json, const fs::path& dataset, const fs::path& out_dir,
                                const std::optional<fs::path>& groundtruth) {
  run::RunOptions options;
  options.dataset = dataset;
  options.out_dir = out_dir;
  options.groundtruth = groundtruth;
  return run_profile_text(profile_json, options);
}

PoseFirstRuns run_pose_first_variants(const std::string& profile_json, const fs::path& dataset, const fs::path& dir) {
  const std::string offline = R"("mode": "offline")";
  PoseFirstRuns r;
  r.whole = run_profile_text(profile_json, dataset, dir / "whole");
  r.late = run_profile_text(with_text_after(profile_json, offline, R"(, "pose_first": "late")"), dataset, dir / "late");
  r.always =
      run_profile_text(with_text_after(profile_json, offline, R"(, "pose_first": "always")"), dataset, dir / "always");
  return r;
}

double max_position_difference(const fs::path& a, const fs::path& b) {
  const eval::Trajectory ta = eval::read_trajectory(a.string()), tb = eval::read_trajectory(b.string());
  if (ta.size() != tb.size()) return std::numeric_limits<double>::infinity();
  double worst = 0.0;
  for (size_t k = 0; k < ta.size(); ++k) {
    if (ta[k].t_ns != tb[k].t_ns) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, (ta[k].p - tb[k].p).norm());
  }
  return worst;
}

namespace {

// RFC 4180 fields, as run_log writes them: a field with a comma, a quote or
// a line break is quoted and its quotes doubled (reasons contain commas).
std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (size_t k = 0; k < line.size(); ++k) {
    const char c = line[k];
    if (quoted) {
      if (c == '"' && k + 1 < line.size() && line[k + 1] == '"') {
        cells.back() += '"';
        ++k;
      } else if (c == '"') {
        quoted = false;
      } else {
        cells.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.emplace_back();
    } else if (c != '\r') {
      cells.back() += c;
    }
  }
  return cells;
}

}  // namespace

std::vector<FrameRow> read_frames_csv(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  if (!in || !std::getline(in, line)) throw std::runtime_error("cannot read the header of " + file.string());
  const std::vector<std::string> names = split_csv_line(line);
  std::vector<FrameRow> rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split_csv_line(line);
    FrameRow row;
    for (size_t k = 0; k < names.size(); ++k) row[names[k]] = k < cells.size() ? cells[k] : std::string();
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace crvios::test_support
