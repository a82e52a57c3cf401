// Running a profile through the host's run path (what `crvios run` does) in
// tests, and reading back the per-frame log it wrote.
#pragma once

#include <crvios/host/run/run.hpp>

#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace crvios::test_support {

/// The baseline msckf profile (profiles/msckf.json's parameters) without
/// the progress line, for end-to-end runs.
inline constexpr const char* kMsckfProfile = R"({
  "name": "msckf-test",
  "estimator": {"plugin": "msckf", "params": {"frontend.max_features": 150, "backend.max_iterations": 10,
                                                "backend.window_size": 20}, "config": {}},
  "policies": [],
  "player": {"mode": "offline"},
  "output": {"progress": false}
})";

/// `text` with `insert` right after the first `anchor` (a profile with one
/// more key); throws std::invalid_argument when `anchor` is not in it.
inline std::string with_text_after(std::string text, const std::string& anchor, const std::string& insert) {
  const size_t at = text.find(anchor);
  if (at == std::string::npos) throw std::invalid_argument("with_text_after: no '" + anchor + "' in the text");
  return text.insert(at + anchor.size(), insert);
}

/// Parses `profile_json` and runs it with `options` (out_dir removed first,
/// no progress line): for runs that need more than a dataset and a folder.
run::RunResult run_profile_text(const std::string& profile_json, run::RunOptions options);

/// Parses `profile_json` (a complete profile, as in profiles/) and runs it on
/// `dataset` into `out_dir` (removed first), without a progress line.
/// `groundtruth` overrides the dataset's own ground truth for the ATE.
run::RunResult run_profile_text(const std::string& profile_json, const std::filesystem::path& dataset,
                                const std::filesystem::path& out_dir,
                                const std::optional<std::filesystem::path>& groundtruth = std::nullopt);

/// A profile (whose text holds "mode": "offline") run on `dataset` as it
/// is and with player.pose_first "late" and "always", into dir/whole,
/// dir/late and dir/always: an estimator split by crvios.pose_first/1
/// solved at once, and giving every front-end pose first.
struct PoseFirstRuns {
  run::RunResult whole, late, always;
};
PoseFirstRuns run_pose_first_variants(const std::string& profile_json, const std::filesystem::path& dataset,
                                      const std::filesystem::path& dir);

/// The largest distance between the positions of two TUM trajectories
/// with the same stamps; infinity when their stamps differ.
double max_position_difference(const std::filesystem::path& a, const std::filesystem::path& b);

/// One row of frames.csv: column name -> text (empty for a missing cell).
using FrameRow = std::map<std::string, std::string>;

/// All rows of a run's frames.csv in file order. Throws std::runtime_error
/// when the file cannot be read or has no header.
std::vector<FrameRow> read_frames_csv(const std::filesystem::path& file);

/// The numeric column `name` of the rows that `keep` accepts (a cell that is
/// not a number is skipped).
template <class Keep>
std::vector<double> column(const std::vector<FrameRow>& rows, const std::string& name, Keep keep) {
  std::vector<double> out;
  for (const FrameRow& row : rows) {
    if (!keep(row)) continue;
    const auto it = row.find(name);
    if (it == row.end() || it->second.empty()) continue;
    try {
      out.push_back(std::stod(it->second));
    } catch (const std::exception&) {
    }
  }
  return out;
}

/// Rows of frames the estimator processed after it had initialized.
inline bool processed_after_init(const FrameRow& row) {
  const auto outcome = row.find("outcome"), status = row.find("status");
  return outcome != row.end() && outcome->second == "processed" && status != row.end() &&
         status->second != "initializing";
}

}  // namespace crvios::test_support
