// Step 3 of the dynamic initializer: velocities and gravity from metric
// poses and the preintegrations from the first frame (dynamic_init.hpp).
#include "crvios/optimization/dynamic_init.hpp"

#include <Eigen/QR>

namespace crvios::optimization {

std::optional<KnownScaleAlignment> align_known_scale(const std::vector<Eigen::Matrix3d>& R_r_b,
                                                     const std::vector<Eigen::Vector3d>& p_r_b,
                                                     const std::vector<ImuPreintegration*>& from_first,
                                                     std::string& reason) {
  const size_t n = R_r_b.size();
  if (n < 3 || p_r_b.size() != n || from_first.size() != n) {
    reason = "alignment: fewer than three frames";
    return std::nullopt;
  }
  // x = [v_r_b0, g_r]. Every frame k constrains them through the position
  // preintegrated over T_k = t_k - t_0:
  //   R_0^T (-T_k v_0 - T_k^2/2 g) = dp_0k - R_0^T (p_k - p_0)
  // A long interval makes the gravity term (T^2/2 g, metres) large against
  // the pose noise (centimetres), which the frame-to-frame intervals do not.
  const Eigen::Matrix3d R0t = R_r_b[0].transpose();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3 * static_cast<Eigen::Index>(n - 1), 6);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(A.rows());
  for (size_t k = 1; k < n; ++k) {
    const ImuPreintegration& pre = *from_first[k];
    const double T = pre.dt();
    if (!(T > 0.0)) {
      reason = "alignment: zero time between frames";
      return std::nullopt;
    }
    const Eigen::Index row = 3 * static_cast<Eigen::Index>(k - 1);
    A.block<3, 3>(row, 0) = -T * R0t;
    A.block<3, 3>(row, 3) = -0.5 * T * T * R0t;
    b.segment<3>(row) = pre.delta().p - R0t * (p_r_b[k] - p_r_b[0]);
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < A.cols()) {
    reason = "alignment: rank-deficient system";
    return std::nullopt;
  }
  const Eigen::VectorXd x = qr.solve(b);
  if (!x.allFinite()) {
    reason = "alignment: non-finite solution";
    return std::nullopt;
  }
  KnownScaleAlignment out;
  const Eigen::Vector3d v0 = x.head<3>();
  out.g_r = x.tail<3>();
  out.v_r_b.push_back(v0);
  // v_k = v_0 + g T_k + R_0 dv_0k.
  for (size_t k = 1; k < n; ++k)
    out.v_r_b.push_back(v0 + out.g_r * from_first[k]->dt() + R_r_b[0] * from_first[k]->delta().v);
  return out;
}

}  // namespace crvios::optimization
