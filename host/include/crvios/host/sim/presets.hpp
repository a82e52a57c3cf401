// Procedural trajectories whose speed and angular-rate statistics match
// EuRoC's Vicon-room sequences, for when no real ground truth is wanted.
//
// Construction: uniform cubic B-splines (as for real ground truth) whose
// control points come from random processes: position control points a
// heading random walk with varying step length, reflected at the flight
// volume (so the whole curve stays inside it: a B-spline lies in the convex
// hull of its control points); orientation control points from camera yaw
// (random walk), pitch (around a slight down-tilt) and roll, turned into
// body orientations through the cam0 extrinsics. The step length and the
// rotation amplitude are then scaled (bisection, same random draws) until
// the mean speed and mean angular rate equal the preset's targets. The
// first control points coincide, so the sequence starts at rest.
#pragma once

#include "crvios/host/calibration.hpp"
#include "crvios/host/sim/motion_stats.hpp"
#include <crvios/core/spline/trajectory.hpp>

#include <Eigen/Geometry>

#include <cstdint>
#include <string>

namespace crvios::sim {

enum class Preset { Easy, Medium, Difficult };

/// "easy", "medium", "difficult"; throws InputError otherwise.
Preset parse_preset(const std::string& text);
std::string to_string(Preset preset);

struct PresetTargets {
  double speed_mean = 0;         ///< m/s over the whole sequence (rest included)
  double angular_rate_mean = 0;  ///< rad/s
  double knot_spacing_s = 0;     ///< sets how fast speed and heading change
  const char* reference = "";    ///< where the targets come from
};

PresetTargets preset_targets(Preset preset);

/// A procedural trajectory matched to explicit targets (what the presets use).
core::Trajectory make_procedural_trajectory(const PresetTargets& targets, double duration_s, double stationary_s,
                                      const Eigen::AlignedBox3d& flight_volume, const Eigen::Isometry3d& T_b_c0,
                                      uint64_t seed, MotionStats* stats = nullptr);

/// A trajectory of stationary_s + duration_s seconds inside flight_volume.
/// T_b_c0 orients the camera (the rig looks roughly horizontally).
/// stats, when given, receives the measured statistics of the result.
core::Trajectory make_preset_trajectory(Preset preset, double duration_s, double stationary_s,
                                  const Eigen::AlignedBox3d& flight_volume, const Eigen::Isometry3d& T_b_c0,
                                  uint64_t seed, MotionStats* stats = nullptr);

}  // namespace crvios::sim
