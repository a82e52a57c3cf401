// Linear-algebra steps of MSCKF-style updates.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/QR>

namespace crvios::common {

/// Projects the linearized measurement r = H_x dx + H_f df + n onto the left
/// null space of H_f (m x k, full column rank k < m): with H_f = Q [R; 0],
/// the last m - k rows of Q^T [H_x r] no longer depend on df. H_x and r are
/// replaced by those rows. Isotropic noise stays isotropic (Q is orthogonal).
inline void project_left_nullspace(const Eigen::MatrixXd& H_f, Eigen::MatrixXd& H_x, Eigen::VectorXd& r) {
  const Eigen::Index m = H_f.rows(), k = H_f.cols(), n = H_x.cols();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(H_f);
  Eigen::MatrixXd Hr(m, n + 1);
  Hr.leftCols(n) = H_x;
  Hr.col(n) = r;
  Hr.applyOnTheLeft(qr.householderQ().adjoint());
  H_x = Hr.bottomLeftCorner(m - k, n);
  r = Hr.bottomRightCorner(m - k, 1);
}

/// Replaces a tall system (rows > cols) by its cols x cols triangular factor
/// and the matching residual (QR); the least-squares information is unchanged
/// for isotropic noise. Systems that are not tall are left as they are.
inline void compress_measurement(Eigen::MatrixXd& H, Eigen::VectorXd& r) {
  const Eigen::Index m = H.rows(), n = H.cols();
  if (m <= n) return;
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(H);
  Eigen::VectorXd qtr = r;
  qtr.applyOnTheLeft(qr.householderQ().adjoint());
  H = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  r = qtr.head(n);
}

/// EKF correction from the normal equations of a measurement r = H dx + n,
/// n ~ N(0, sigma^2 I), whose Jacobian is zero outside the state block
/// [c0, c0 + nc) (the MSCKF's clones): A = H_c^T H_c / sigma^2 (nc x nc) and
/// b = H_c^T r / sigma^2. By the push-through identity the Kalman gain is
/// K = P (H^T H P + sigma^2 I)^-1 H^T, and with H zero outside the block
///   dx = P_:c (I + A P_cc)^-1 b,   P <- P - P_:c (I + A P_cc)^-1 A P_c:,
/// which needs neither the stacked rows nor their QR: the cost is
/// O(nc^2 n) however many rows the features give. I + A P_cc is similar to
/// I + P^1/2 A P^1/2, so its eigenvalues are >= 1 and LU is safe. P is left
/// untouched and false returned if the result is not finite or has a
/// negative variance.
inline bool normal_equations_update(Eigen::MatrixXd& P, Eigen::Index c0, const Eigen::MatrixXd& A,
                                    const Eigen::VectorXd& b, Eigen::VectorXd* dx) {
  const Eigen::Index n = P.rows(), nc = A.rows();
  Eigen::MatrixXd M = A * P.block(c0, c0, nc, nc);
  M.diagonal().array() += 1.0;
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(M);
  Eigen::MatrixXd rhs(nc, n + 1);
  rhs.leftCols(n).noalias() = A * P.middleRows(c0, nc);
  rhs.col(n) = b;
  const Eigen::MatrixXd Y = lu.solve(rhs);
  Eigen::MatrixXd P_new = P;
  P_new.noalias() -= P.middleCols(c0, nc) * Y.leftCols(n);
  *dx = P.middleCols(c0, nc) * Y.col(n);
  P_new = (0.5 * (P_new + P_new.transpose())).eval();
  if (!dx->allFinite() || !P_new.allFinite() || (P_new.diagonal().array() < 0.0).any()) return false;
  P.swap(P_new);
  return true;
}

}  // namespace crvios::common
