// The files of a run folder written as the run goes, one flushed line at a
// time, so that a killed run leaves readable files:
//   frames.csv      one row per incoming frame (columns: profiles/README.md)
//   trajectory.tum  "t x y z qx qy qz qw", T_w_i at each processed frame with a valid pose
//   log.txt         non-fatal events (refused parameter changes, policy errors, dataset skips)
//   calibration.csv the calibration an estimator refines online, after each
//                   processed frame (crvios.calibration_estimate/1; only when it has one)
#pragma once

#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "crvios/host/eval/trajectory.hpp"
#include "crvios/host/run/player.hpp"

namespace crvios::run {

/// Quotes a CSV field when it holds a comma, a quote or a line break (RFC 4180).
std::string csv_field(const std::string& text);

/// The fixed columns of frames.csv, before the parameter columns.
const std::vector<std::string>& frame_log_leading_columns();
/// The columns after the parameter columns.
const std::vector<std::string>& frame_log_trailing_columns();

/// A line-flushed text file (created/truncated). Thread-safe. A line that
/// cannot be written whole (disk full, file size limit) is cut off again, so
/// that the file always ends with the last complete line.
class LineFile {
 public:
  explicit LineFile(const std::filesystem::path& path);
  ~LineFile();
  LineFile(const LineFile&) = delete;
  LineFile& operator=(const LineFile&) = delete;
  /// Writes `line` and a newline, then flushes. Throws crvios::OutputError
  /// on a write failure, and on every write after one.
  void write_line(const std::string& line);
  const std::filesystem::path& path() const { return path_; }
  size_t lines() const { return lines_; }

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  std::mutex mutex_;
  long whole_bytes_ = 0;  ///< the file's length up to its last complete line
  size_t lines_ = 0;
  std::string failure_;   ///< set by the first failed write
};

/// Writes frames.csv, trajectory.tum and log.txt of a run folder.
class RunLog : public PlayerObserver {
 public:
  /// Creates the three files in `dir` (which must exist).
  explicit RunLog(const std::filesystem::path& dir);

  void on_start(const std::vector<std::string>& logged_params) override;
  void on_frame(const FrameRecord& record) override;
  void on_pose(const crvios_state& state) override;
  void on_message(const std::string& message) override;

  /// The frames.csv row of a record (no newline), for tests.
  static std::string format_row(const FrameRecord& record);
  /// The calibration.csv header and row of a record with a calibration.
  static std::string calibration_header(uint32_t camera_count);
  static std::string calibration_row(const FrameRecord& record);

  size_t poses_written() const { return trajectory_.lines(); }
  size_t messages() const { return messages_; }

 private:
  LineFile frames_;
  LineFile trajectory_;
  LineFile log_;
  std::filesystem::path dir_;
  std::unique_ptr<LineFile> calibration_;  ///< made with the first calibration estimate
  uint32_t calibration_cameras_ = 0;
  size_t messages_ = 0;
  bool header_written_ = false;
};

/// Writes `content` to `path` atomically (temporary file + rename), so a
/// reader never sees half a file.
void write_file_atomically(const std::filesystem::path& path, const std::string& content);

}  // namespace crvios::run
