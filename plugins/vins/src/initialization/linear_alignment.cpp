// Velocities, gravity and metric scale from the SfM and the preintegrations
// (VINS-Mono Sec. V-B-2 and V-B-3).
#include "alignment.hpp"

#include <Eigen/QR>
#include <cmath>
#include <sstream>

namespace crvios::vins::init {

namespace {

// Gravity enters the system as g = g_offset + g_basis w, so that one
// assembly serves the free 3-vector (basis I, offset 0) and the refinement
// on the sphere (basis B 3x2, offset G g_hat). x = [v_b (3N), w, s].
struct LinearProblem {
  const std::vector<Eigen::Matrix3d>& R_c0_b;
  const std::vector<Eigen::Vector3d>& p_c0_c;
  const std::vector<optimization::ImuPreintegration*>& preintegrations;
  Eigen::Vector3d p_i_c;

  std::optional<Eigen::VectorXd> solve(const Eigen::MatrixXd& g_basis, const Eigen::Vector3d& g_offset) const {
    const Eigen::Index frames = static_cast<Eigen::Index>(R_c0_b.size());
    const Eigen::Index m = g_basis.cols(), g_col = 3 * frames, s_col = g_col + m;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6 * (frames - 1), s_col + 1);
    Eigen::VectorXd b(A.rows());
    for (Eigen::Index j = 1; j < frames; ++j) {
      const Eigen::Index i = j - 1, row = 6 * i;
      const auto& pre = *preintegrations[static_cast<std::size_t>(j)];
      const Eigen::Matrix3d& R_i = R_c0_b[static_cast<std::size_t>(i)];
      const Eigen::Matrix3d& R_j = R_c0_b[static_cast<std::size_t>(j)];
      const Eigen::Matrix3d R_bi_bj = R_i.transpose() * R_j;
      const double dt = pre.dt();
      const Eigen::Matrix3d dp_dg = -0.5 * dt * dt * R_i.transpose(), dv_dg = -dt * R_i.transpose();
      A.block<3, 3>(row, 3 * i) = -dt * Eigen::Matrix3d::Identity();
      A.block(row, g_col, 3, m) = dp_dg * g_basis;
      A.block<3, 1>(row, s_col) =
          R_i.transpose() * (p_c0_c[static_cast<std::size_t>(j)] - p_c0_c[static_cast<std::size_t>(i)]);
      b.segment<3>(row) = pre.delta().p + R_bi_bj * p_i_c - p_i_c - dp_dg * g_offset;
      A.block<3, 3>(row + 3, 3 * i) = -Eigen::Matrix3d::Identity();
      A.block<3, 3>(row + 3, 3 * j) = R_bi_bj;
      A.block(row + 3, g_col, 3, m) = dv_dg * g_basis;
      b.segment<3>(row + 3) = pre.delta().v - dv_dg * g_offset;
    }
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
    if (qr.rank() < A.cols()) return std::nullopt;
    Eigen::VectorXd x = qr.solve(b);
    if (!x.allFinite()) return std::nullopt;
    return x;
  }
};

// Orthonormal B (3x2) with g_hat^T B = 0.
Eigen::Matrix<double, 3, 2> tangent_basis(const Eigen::Vector3d& g_hat) {
  const Eigen::Vector3d a = std::abs(g_hat.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = (a - g_hat * g_hat.dot(a)).normalized();
  B.col(1) = g_hat.cross(B.col(0));
  return B;
}

}  // namespace

std::optional<Alignment> align_visual_inertial(const std::vector<Eigen::Matrix3d>& R_c0_b,
                                               const std::vector<Eigen::Vector3d>& p_c0_c,
                                               const std::vector<optimization::ImuPreintegration*>& preintegrations,
                                               const Eigen::Vector3d& p_i_c, const InitOptions& options,
                                               std::string& reason) {
  constexpr int kRefinements = 4;
  const LinearProblem problem{R_c0_b, p_c0_c, preintegrations, p_i_c};
  const Eigen::Index frames = static_cast<Eigen::Index>(R_c0_b.size()), g_col = 3 * frames;
  std::ostringstream out;

  std::optional<Eigen::VectorXd> x = problem.solve(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  if (!x) {
    reason = "alignment: degenerate linear system";
    return std::nullopt;
  }
  Eigen::Vector3d g = x->segment<3>(g_col);
  double scale = (*x)[g_col + 3];
  const double g_error = std::abs(g.norm() - options.gravity);
  if (!(scale > 0.0) || !(g_error <= options.max_gravity_error * options.gravity)) {
    out << "alignment: scale " << scale << ", |g| " << g.norm();
    reason = out.str();
    return std::nullopt;
  }

  for (int iteration = 0; iteration < kRefinements; ++iteration) {
    const Eigen::Vector3d g_hat = g.normalized();
    const Eigen::Matrix<double, 3, 2> B = tangent_basis(g_hat);
    x = problem.solve(B, options.gravity * g_hat);
    if (!x) {
      reason = "alignment: degenerate linear system in the gravity refinement";
      return std::nullopt;
    }
    g = (options.gravity * g_hat + B * x->segment<2>(g_col)).normalized() * options.gravity;
  }
  // Velocities and scale once more at the final gravity (no gravity unknowns).
  x = problem.solve(Eigen::MatrixXd(3, 0), g);
  if (!x) {
    reason = "alignment: degenerate linear system at the refined gravity";
    return std::nullopt;
  }
  scale = (*x)[g_col];
  if (!(scale > 0.0)) {
    out << "alignment: scale " << scale << " after the gravity refinement";
    reason = out.str();
    return std::nullopt;
  }

  Alignment alignment;
  alignment.scale = scale;
  alignment.g_c0 = g;
  for (Eigen::Index k = 0; k < frames; ++k) alignment.v_b.push_back(x->segment<3>(3 * k));
  return alignment;
}

}  // namespace crvios::vins::init
