// Umeyama (1991) similarity alignment and rpg's 4-DoF position+yaw variant.
#include "crvios/host/eval/alignment.hpp"

#include "crvios/host/error.hpp"

#include <Eigen/SVD>

#include <cmath>

namespace crvios::eval {

std::string to_string(Alignment alignment) {
  switch (alignment) {
    case Alignment::PosYaw: return "posyaw";
    case Alignment::SE3: return "se3";
    case Alignment::Sim3: return "sim3";
    case Alignment::None: return "none";
  }
  return "?";
}

Alignment parse_alignment(const std::string& text) {
  if (text == "posyaw") return Alignment::PosYaw;
  if (text == "se3") return Alignment::SE3;
  if (text == "sim3") return Alignment::Sim3;
  if (text == "none") return Alignment::None;
  throw InputError("unknown alignment '" + text + "', expected one of posyaw, se3, sim3, none");
}

SimilarityTransform align_positions(const std::vector<Eigen::Vector3d>& p_gt,
                                    const std::vector<Eigen::Vector3d>& p_est, Alignment alignment) {
  if (p_gt.size() != p_est.size())
    throw std::invalid_argument("align_positions: point lists differ in size");
  const size_t n = p_gt.size();
  const size_t needed = alignment == Alignment::None ? 1 : (alignment == Alignment::PosYaw ? 2 : 3);
  if (n < needed)
    throw InputError("alignment " + to_string(alignment) + " needs at least " + std::to_string(needed) +
                     " matched poses, got " + std::to_string(n));
  SimilarityTransform S;
  if (alignment == Alignment::None) return S;

  Eigen::Vector3d mu_gt = Eigen::Vector3d::Zero(), mu_est = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    mu_gt += p_gt[i];
    mu_est += p_est[i];
  }
  mu_gt /= static_cast<double>(n);
  mu_est /= static_cast<double>(n);

  // Sigma = 1/n sum (gt - mu_gt)(est - mu_est)^T; var_est = 1/n sum |est - mu_est|^2.
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
  double var_est = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d g = p_gt[i] - mu_gt, e = p_est[i] - mu_est;
    sigma += g * e.transpose();
    var_est += e.squaredNorm();
  }
  sigma /= static_cast<double>(n);
  var_est /= static_cast<double>(n);
  if (!(var_est > 1e-18)) throw InputError("cannot align: the estimated positions all coincide");

  if (alignment == Alignment::PosYaw) {
    // max over theta of sum gt_i . Rz(theta) est_i = cos(theta) B + sin(theta) A.
    const double A = sigma(1, 0) - sigma(0, 1);
    const double B = sigma(0, 0) + sigma(1, 1);
    const double theta = std::atan2(A, B);
    S.R = Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  } else {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) D(2, 2) = -1;
    S.R = svd.matrixU() * D * svd.matrixV().transpose();
    if (alignment == Alignment::Sim3) S.s = (svd.singularValues().asDiagonal() * D).trace() / var_est;
  }
  S.t = mu_gt - S.s * S.R * mu_est;
  return S;
}

}  // namespace crvios::eval
