// Linear-algebra steps of MSCKF-style updates.
#pragma once

#include <Eigen/Core>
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

}  // namespace crvios::common
