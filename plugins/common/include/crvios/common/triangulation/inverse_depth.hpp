// Multi-view triangulation of one point from normalized image observations,
// parameterized by inverse depth in an anchor camera a (MSCKF, Mourikis &
// Roumeliotis 2007): p_a = (alpha, beta, 1) / rho. Levenberg-Marquardt on the
// reprojection error in normalized coordinates, from a linear (DLT-style)
// initial guess. Works for any mix of cameras and times: every observation
// carries the transform from the anchor camera to its own camera.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace crvios::common {

struct BearingObservation {
  Eigen::Matrix3d R_c_a = Eigen::Matrix3d::Identity();  ///< anchor camera -> this camera
  Eigen::Vector3d t_c_a = Eigen::Vector3d::Zero();      ///< p_c = R_c_a * p_a + t_c_a
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();         ///< normalized undistorted coordinates
};

struct TriangulationOptions {
  int max_iterations = 10;           ///< LM iterations (the MSCKF's Lambda)
  double min_depth = 0.1;            ///< m, in every observing camera
  double max_depth = 60.0;           ///< m, in the anchor camera
  /// RMS over observations of the 2D reprojection error, normalized units.
  /// 6.5e-3 is 3 px at f = 460: with 1 px noise per axis a correct point has
  /// an expected RMS of about sqrt(2 (m - 3) / m) px, i.e. 1.3 px for ten
  /// observations, so a gate near 1.4 px would refuse a third of good points.
  double max_rms_error = 6.5e-3;
  double min_parallax_rad = 0.0;     ///< largest angle between rays; 0 disables
  double convergence_step = 1e-7;    ///< stop when the parameter step is below this
};

enum class TriangulationStatus {
  Ok,
  TooFewObservations,
  BadInitialGuess,    ///< the linear solution is behind a camera or degenerate
  BehindCamera,       ///< after refinement, depth below min_depth in some camera
  TooFar,             ///< beyond max_depth (or rho <= 0)
  LargeError,         ///< RMS reprojection error above max_rms_error
  LowParallax,        ///< rays nearly parallel
  NotFinite
};

const char* to_string(TriangulationStatus status);

struct TriangulationResult {
  TriangulationStatus status = TriangulationStatus::TooFewObservations;
  Eigen::Vector3d p_a = Eigen::Vector3d::Zero();    ///< point in the anchor camera
  Eigen::Vector3d inverse_depth = Eigen::Vector3d::Zero();  ///< alpha, beta, rho
  int iterations = 0;
  double rms_error = 0.0;  ///< sqrt(sum of squared 2D errors / observations), normalized units
  bool ok() const { return status == TriangulationStatus::Ok; }
};

/// Linear least-squares point (in the anchor frame) minimizing the algebraic
/// error [x]_x (R p + t) = 0 over all observations. Returns false if the
/// normal matrix is singular.
bool triangulate_linear(const std::vector<BearingObservation>& observations, Eigen::Vector3d* p_a);

/// Refines (and checks) a point; at least two observations are needed.
TriangulationResult triangulate_inverse_depth(const std::vector<BearingObservation>& observations,
                                              const TriangulationOptions& options = {});

}  // namespace crvios::common
