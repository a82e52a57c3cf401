#include "crvios/host/sim/camera_model.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace crvios::sim {

CameraModel::CameraModel(const CameraCalibration& calibration) : calibration_(calibration) {
  const auto& d = calibration_.distortion_coefficients;
  for (size_t j = 0; j < std::min<size_t>(d.size(), 5); ++j) k_[j] = d[j];
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector2d& x) const {
  switch (calibration_.distortion) {
    case Distortion::None:
      return x;
    case Distortion::Radtan: {
      // k1 k2 p1 p2 [k3]
      const double r2 = x.squaredNorm();
      const double radial = 1.0 + r2 * (k_[0] + r2 * (k_[1] + r2 * k_[4]));
      const double xy = x[0] * x[1];
      return {x[0] * radial + 2.0 * k_[2] * xy + k_[3] * (r2 + 2.0 * x[0] * x[0]),
              x[1] * radial + k_[2] * (r2 + 2.0 * x[1] * x[1]) + 2.0 * k_[3] * xy};
    }
    case Distortion::Equidistant: {
      const double r = x.norm();
      if (r < 1e-12) return x;
      const double th = std::atan(r), th2 = th * th;
      const double thd = th * (1.0 + th2 * (k_[0] + th2 * (k_[1] + th2 * (k_[2] + th2 * k_[3]))));
      return x * (thd / r);
    }
  }
  return x;
}

Eigen::Vector2d CameraModel::undistort(const Eigen::Vector2d& x_d) const {
  if (calibration_.distortion == Distortion::None) return x_d;
  Eigen::Vector2d x = x_d;
  const double h = 1e-7;
  for (int it = 0; it < 30; ++it) {
    const Eigen::Vector2d r = distort(x) - x_d;
    if (r.norm() < 1e-14) break;
    Eigen::Matrix2d J;
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d e = Eigen::Vector2d::Zero();
      e[j] = h;
      J.col(j) = (distort(x + e) - distort(x - e)) / (2 * h);
    }
    x -= J.inverse() * r;
  }
  return x;
}

bool CameraModel::project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv) const {
  if (!(p_c.z() > 0)) return false;
  const Eigen::Vector2d d = distort(p_c.head<2>() / p_c.z());
  uv = {calibration_.fx * d[0] + calibration_.cx, calibration_.fy * d[1] + calibration_.cy};
  return true;
}

Eigen::Vector3d CameraModel::unproject(const Eigen::Vector2d& uv) const {
  const Eigen::Vector2d d((uv[0] - calibration_.cx) / calibration_.fx, (uv[1] - calibration_.cy) / calibration_.fy);
  const Eigen::Vector2d x = undistort(d);
  return Eigen::Vector3d(x[0], x[1], 1.0).normalized();
}

}  // namespace crvios::sim
