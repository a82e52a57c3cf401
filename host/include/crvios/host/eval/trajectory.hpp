// Stamped pose trajectories and their files: EuRoC ASL ground-truth csv and
// TUM text (the format evo and rpg_trajectory_evaluation read).
//
// A pose is T_w_b: the body (IMU) frame b expressed in the world frame w,
// p_w_b = p, R_w_b = q (Hamilton, unit norm).
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace crvios::eval {

struct StampedPose {
  int64_t t_ns = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};

/// Poses in increasing time order (strictly, unless read with allow_equal_times).
using Trajectory = std::vector<StampedPose>;

enum class TrajectoryFormat {
  EurocCsv,  ///< "t_ns,px,py,pz,qw,qx,qy,qz[,...]", '#' header lines
  Tum,       ///< "t_s px py pz qx qy qz qw", '#' comment lines
};

/// Decides the format from the first data line: commas -> EuRoC csv, spaces ->
/// TUM. Throws InputError if the file cannot be read or holds no data line.
TrajectoryFormat detect_trajectory_format(const std::string& path);

struct ReadOptions {
  /// Accept a pose with the same time as the previous one (both are kept, as
  /// rpg_trajectory_evaluation and evo keep them; real VIO outputs contain
  /// such repeats). A time before the previous one is always an error.
  bool allow_equal_times = false;
};

/// What the reader tolerated, so the caller can warn about it.
struct ReadReport {
  TrajectoryFormat format = TrajectoryFormat::Tum;
  size_t equal_times = 0;       ///< poses whose time equals the previous pose's
  long first_equal_line = 0;    ///< line of the first of them
  size_t normalized = 0;        ///< quaternions with |norm - 1| > 1e-6 that were normalized
};

/// Reads a trajectory, detecting the format. Throws InputError naming
/// "file:line" for: a wrong field count, a non-numeric or non-finite field, a
/// time not after the previous one (equal allowed with allow_equal_times), a
/// quaternion whose norm is far from 1 (|norm - 1| > 1e-2; smaller deviations
/// are normalized) or zero, and for a file without any pose. TUM seconds are
/// converted to ns exactly from the decimal text (no double rounding of the
/// 1.4e9 s epoch).
Trajectory read_trajectory(const std::string& path, const ReadOptions& options = {}, ReadReport* report = nullptr);
Trajectory read_trajectory(const std::string& path, TrajectoryFormat format, const ReadOptions& options = {},
                           ReadReport* report = nullptr);
/// The same from a file's text (the fuzz harnesses); `name` stands for the
/// file in messages.
Trajectory read_trajectory_text(const std::string& text, const std::string& name, const ReadOptions& options = {},
                                ReadReport* report = nullptr);

/// "1403715529.112143517" from 1403715529112143517 (ns precision, sign kept).
std::string format_tum_time(int64_t t_ns);

/// Writes one pose per line in TUM format and flushes after each, so that a
/// killed run leaves a readable file. Not thread-safe.
/// One TUM line "t x y z qx qy qz qw" (no newline), as TumWriter writes it.
std::string format_tum_line(int64_t t_ns, const Eigen::Vector3d& p_w_b, const Eigen::Quaterniond& q_w_b);

class TumWriter {
 public:
  /// Creates/truncates `path`; throws InputError if it cannot be opened.
  /// With `header`, writes "# timestamp tx ty tz qx qy qz qw" first.
  explicit TumWriter(const std::string& path, bool header = false);
  ~TumWriter();
  TumWriter(const TumWriter&) = delete;
  TumWriter& operator=(const TumWriter&) = delete;

  /// Appends "t x y z qx qy qz qw" and flushes. Throws std::runtime_error on a
  /// write failure (disk full).
  void write(const StampedPose& pose);
  void write(int64_t t_ns, const Eigen::Vector3d& p_w_b, const Eigen::Quaterniond& q_w_b);

  const std::string& path() const { return path_; }
  size_t count() const { return count_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  size_t count_ = 0;
};

/// Writes a whole trajectory as TUM (used for the aligned estimate dump).
void write_tum(const std::string& path, const Trajectory& trajectory);

}  // namespace crvios::eval
