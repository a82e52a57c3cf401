// A real ground-truth file as the simulator's motion source: EuRoC ASL csv
// (state_groundtruth_estimate0/data.csv, ns) or TUM (s), read with the eval
// module's reader; the ASL file's bias columns, when present, give the
// simulated IMU's initial biases.
#pragma once

#include <crvios/core/spline/trajectory.hpp>

#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace crvios::sim {

struct GroundTruthInput {
  std::string path;
  std::vector<int64_t> t_ns;
  std::vector<Eigen::Vector3d> p_w_b;
  std::vector<Eigen::Quaterniond> q_w_b;
  /// First row's b_w / b_a columns of an ASL file that has them.
  std::optional<Eigen::Vector3d> bias_gyro, bias_accel;

  /// Seconds since t_ns.front() of every sample.
  std::vector<double> times_s() const;
};

/// Reads the file (format detected: commas = ASL csv, spaces = TUM). Throws
/// InputError naming file:line on bad content, or when the file holds fewer
/// than 2 s of poses.
GroundTruthInput read_ground_truth_input(const std::string& path);

/// The fitted trajectory of a ground-truth input (time 0 = first sample).
core::Trajectory fit_ground_truth(const GroundTruthInput& input, const core::FitOptions& options = {},
                            core::FitReport* report = nullptr);

}  // namespace crvios::sim
