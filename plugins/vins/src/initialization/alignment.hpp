// Visual-inertial alignment of the up-to-scale SfM (private to vins_core),
// VINS-Mono Sec. V-B. Frames: c0 the SfM reference camera, b_k the IMU at
// frame k; R_c0_b[k] = R_c0_ck R_c_i from the SfM and the extrinsic.
// preintegrations[k] (k >= 1) is the preintegration from frame k - 1 to k;
// element 0 is unused (nullptr).
#pragma once

#include <crvios/optimization/imu_preintegration.hpp>
#include <crvios/vins/initialization/initializer.hpp>

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace crvios::vins::init {

// The gyro bias comes first, from the shared estimate_gyro_bias
// (crvios/optimization/gyro_bias_alignment.hpp).

struct Alignment {
  double scale = 0.0;                        ///< metric / SfM units
  Eigen::Vector3d g_c0 = Eigen::Vector3d::Zero();  ///< gravity vector in c0, |g_c0| = options.gravity
  std::vector<Eigen::Vector3d> v_b;          ///< per frame, the IMU velocity in its own frame b_k
};

/// Velocities, gravity and scale from the linear system of VINS-Mono eq. (11)
/// over x = [v_b0, ..., v_bN-1, g_c0, s]: for every pair i = k - 1, j = k,
/// with dt, dp, dv the preintegration (at its linearization bias), c the
/// SfM camera centres p_c0_c and p_i_c the extrinsic translation,
///   -dt v_bi - dt^2/2 R_i^T g + R_i^T (c_j - c_i) s = dp + R_i^T R_j p_i_c - p_i_c
///   -v_bi + R_i^T R_j v_bj - dt R_i^T g            = dv
/// (R_i = R_c0_b[i]), solved by column-pivoting QR. Refused when the
/// system is rank-deficient, s <= 0 or | |g| - options.gravity | exceeds
/// options.max_gravity_error * options.gravity. Then g is refined on its
/// sphere: g = G g_hat + B w with B an orthonormal tangent basis at g_hat,
/// the system solved for [v, w, s], g_hat renewed, four times; then v and s
/// solved once more at the final g, and s must still be positive.
std::optional<Alignment> align_visual_inertial(const std::vector<Eigen::Matrix3d>& R_c0_b,
                                               const std::vector<Eigen::Vector3d>& p_c0_c,
                                               const std::vector<optimization::ImuPreintegration*>& preintegrations,
                                               const Eigen::Vector3d& p_i_c, const InitOptions& options,
                                               std::string& reason);

}  // namespace crvios::vins::init
