// Synthetic trajectories for the eval tests: a smooth 3D path with varying
// orientation, and helpers to transform it.
#pragma once

#include "crvios/host/eval/alignment.hpp"
#include "crvios/host/eval/trajectory.hpp"

#include <cmath>
#include <string>

namespace crvios::eval::testing {

/// n poses at 10 Hz on a Lissajous-like path (a few metres, z varying) with
/// roll/pitch/yaw all changing, starting at t0.
inline Trajectory lissajous(size_t n, int64_t t0_ns = 1403715529000000000LL) {
  Trajectory traj;
  for (size_t k = 0; k < n; ++k) {
    const double s = 0.05 * static_cast<double>(k);
    StampedPose pose;
    pose.t_ns = t0_ns + static_cast<int64_t>(k) * 100000000LL;
    pose.p = {2.0 * std::sin(s), 1.5 * std::sin(1.7 * s + 0.3), 1.0 + 0.4 * std::sin(0.6 * s)};
    pose.q = Eigen::AngleAxisd(0.8 * std::sin(0.9 * s), Eigen::Vector3d::UnitZ()) *
             Eigen::AngleAxisd(0.3 * std::sin(1.3 * s), Eigen::Vector3d::UnitY()) *
             Eigen::AngleAxisd(0.25 * std::cos(0.7 * s), Eigen::Vector3d::UnitX());
    traj.push_back(pose);
  }
  return traj;
}

/// Straight line along x, constant orientation, `step` metres apart, 10 Hz.
inline Trajectory straight_line(size_t n, double step) {
  Trajectory traj;
  for (size_t k = 0; k < n; ++k) {
    StampedPose pose;
    pose.t_ns = 1000000000LL + static_cast<int64_t>(k) * 100000000LL;
    pose.p = {step * static_cast<double>(k), 0.0, 1.0};
    pose.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
    traj.push_back(pose);
  }
  return traj;
}

inline SimilarityTransform make_transform(double s, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  SimilarityTransform S;
  S.s = s;
  S.R = R;
  S.t = t;
  return S;
}

inline Eigen::Matrix3d rpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

/// Deterministic pseudo-noise in [-1, 1] (no <random> distribution, whose
/// output differs across standard libraries).
inline double pseudo_noise(size_t k, int axis) {
  const double x = std::sin(12.9898 * static_cast<double>(k) + 78.233 * axis) * 43758.5453;
  return 2.0 * (x - std::floor(x)) - 1.0;
}

inline std::string tmp_path(const std::string& name) {
  return std::string(CRVIOS_TEST_TMP_DIR) + "/eval_" + name;
}

}  // namespace crvios::eval::testing
