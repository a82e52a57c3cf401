#include "crvios/core/camera/camera_model.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace crvios::core {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("camera model: " + what); }

const char* model_name(DistortionModel m) {
  switch (m) {
    case DistortionModel::None: return "none";
    case DistortionModel::Radtan: return "radtan";
    case DistortionModel::Equidistant: return "equidistant";
  }
  return "?";
}

}  // namespace

CameraModel::CameraModel(int width, int height, double fx, double fy, double cx, double cy,
                         DistortionModel model, std::vector<double> coefficients)
    : width_(width), height_(height), fx_(fx), fy_(fy), cx_(cx), cy_(cy), model_(model),
      coeffs_(std::move(coefficients)) {
  if (width_ <= 0 || height_ <= 0) {
    std::ostringstream s;
    s << "image size " << width_ << "x" << height_ << " (expected positive width and height)";
    fail(s.str());
  }
  if (!(std::isfinite(fx_) && fx_ > 0 && std::isfinite(fy_) && fy_ > 0)) {
    std::ostringstream s;
    s << "focal length fx=" << fx_ << " fy=" << fy_ << " (expected finite and > 0)";
    fail(s.str());
  }
  if (!std::isfinite(cx_) || !std::isfinite(cy_)) fail("principal point is not finite");
  for (size_t k = 0; k < coeffs_.size(); ++k)
    if (!std::isfinite(coeffs_[k])) fail("distortion coefficient " + std::to_string(k) + " is not finite");
  const size_t n = coeffs_.size();
  const bool ok = (model_ == DistortionModel::None && n == 0) ||
                  (model_ == DistortionModel::Radtan && (n == 4 || n == 5)) ||
                  (model_ == DistortionModel::Equidistant && n == 4);
  if (!ok) {
    std::ostringstream s;
    s << n << " distortion coefficients for model " << model_name(model_)
      << " (expected: none 0, radtan 4 or 5, equidistant 4)";
    fail(s.str());
  }
  // Radtan with k3 = 0 is the 4-coefficient model; keep one code path.
  if (model_ == DistortionModel::Radtan && n == 4) coeffs_.push_back(0.0);
}

CameraModel CameraModel::from_abi(const crvios_camera_calibration& c) {
  if (c.struct_size < sizeof(crvios_camera_calibration)) {
    std::ostringstream s;
    s << "crvios_camera_calibration.struct_size " << c.struct_size << " (expected >= "
      << sizeof(crvios_camera_calibration) << ")";
    fail(s.str());
  }
  if (c.camera_model != CRVIOS_CAMERA_PINHOLE)
    fail("camera_model " + std::to_string(c.camera_model) + " (expected CRVIOS_CAMERA_PINHOLE)");
  DistortionModel model;
  switch (c.distortion_model) {
    case CRVIOS_DISTORTION_NONE: model = DistortionModel::None; break;
    case CRVIOS_DISTORTION_RADTAN: model = DistortionModel::Radtan; break;
    case CRVIOS_DISTORTION_EQUIDISTANT: model = DistortionModel::Equidistant; break;
    default: fail("distortion_model " + std::to_string(c.distortion_model) + " (expected 0, 1 or 2)");
  }
  if (c.distortion_count > 8)
    fail("distortion_count " + std::to_string(c.distortion_count) + " (expected <= 8)");
  std::vector<double> coeffs(c.distortion, c.distortion + c.distortion_count);
  // An ABI radtan record may carry k3 = 0 explicitly or leave it out.
  return CameraModel(static_cast<int>(c.width), static_cast<int>(c.height), c.intrinsics[0], c.intrinsics[1],
                     c.intrinsics[2], c.intrinsics[3], model, std::move(coeffs));
}

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d K;
  K << fx_, 0, cx_, 0, fy_, cy_, 0, 0, 1;
  return K;
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector2d& x_n, Eigen::Matrix2d* J) const {
  const double x = x_n.x(), y = x_n.y();
  switch (model_) {
    case DistortionModel::None:
      if (J) J->setIdentity();
      return x_n;
    case DistortionModel::Radtan: {
      const double k1 = coeffs_[0], k2 = coeffs_[1], p1 = coeffs_[2], p2 = coeffs_[3], k3 = coeffs_[4];
      const double r2 = x * x + y * y;
      const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
      if (J) {
        // d(radial)/d(r2)
        const double dr = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
        (*J)(0, 0) = radial + 2.0 * x * x * dr + 2.0 * p1 * y + 6.0 * p2 * x;
        (*J)(0, 1) = 2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y;
        (*J)(1, 0) = 2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y;
        (*J)(1, 1) = radial + 2.0 * y * y * dr + 6.0 * p1 * y + 2.0 * p2 * x;
      }
      return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
              y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
    }
    case DistortionModel::Equidistant: {
      const double k1 = coeffs_[0], k2 = coeffs_[1], k3 = coeffs_[2], k4 = coeffs_[3];
      const double r = std::sqrt(x * x + y * y);
      if (r < 1e-12) {
        // s(r) = theta_d / r -> 1 with zero slope at the centre.
        if (J) J->setIdentity();
        return x_n;
      }
      const double th = std::atan(r);
      const double t2 = th * th;
      const double poly = 1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)));
      const double th_d = th * poly;
      const double s = th_d / r;
      if (J) {
        const double dthd_dth = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
        const double dth_dr = 1.0 / (1.0 + r * r);
        const double ds_dr = (dthd_dth * dth_dr * r - th_d) / (r * r);
        *J = s * Eigen::Matrix2d::Identity() + (ds_dr / r) * x_n * x_n.transpose();
      }
      return s * x_n;
    }
  }
  return x_n;
}

Eigen::Vector2d CameraModel::undistort(const Eigen::Vector2d& x_d, bool* converged) const {
  if (converged) *converged = true;
  switch (model_) {
    case DistortionModel::None:
      return x_d;
    case DistortionModel::Radtan: {
      Eigen::Vector2d x = x_d;
      double err = 0.0;
      for (int it = 0; it < 30; ++it) {
        Eigen::Matrix2d J;
        const Eigen::Vector2d f = distort(x, &J) - x_d;
        err = f.norm();
        if (err < 1e-15) break;
        const double det = J.determinant();
        if (!(std::abs(det) > 1e-12)) break;  // fold of the distortion: no further progress
        x -= J.inverse() * f;
      }
      err = (distort(x) - x_d).norm();
      if (converged) *converged = std::isfinite(err) && err < 1e-10;
      return x;
    }
    case DistortionModel::Equidistant: {
      const double k1 = coeffs_[0], k2 = coeffs_[1], k3 = coeffs_[2], k4 = coeffs_[3];
      const double r_d = x_d.norm();
      if (r_d < 1e-12) return x_d;
      double th = r_d;
      double err = 0.0;
      for (int it = 0; it < 30; ++it) {
        const double t2 = th * th;
        const double f = th * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)))) - r_d;
        const double df = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
        err = std::abs(f);
        if (err < 1e-15 || !(std::abs(df) > 1e-12)) break;
        th -= f / df;
      }
      const double t2 = th * th;
      err = std::abs(th * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)))) - r_d);
      const bool ok = std::isfinite(err) && err < 1e-10 && th >= 0.0 && th < 0.5 * M_PI;
      if (converged) *converged = ok;
      if (!(th >= 0.0 && th < 0.5 * M_PI)) return {kNaN, kNaN};
      return x_d * (std::tan(th) / r_d);
    }
  }
  return x_d;
}

Eigen::Vector2d CameraModel::normalized_to_pixel(const Eigen::Vector2d& x_n) const {
  const Eigen::Vector2d d = distort(x_n);
  return {fx_ * d.x() + cx_, fy_ * d.y() + cy_};
}

Eigen::Vector2d CameraModel::pixel_to_normalized(const Eigen::Vector2d& uv) const {
  return undistort({(uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_});
}

Eigen::Vector3d CameraModel::unproject(const Eigen::Vector2d& uv) const {
  const Eigen::Vector2d n = pixel_to_normalized(uv);
  return {n.x(), n.y(), 1.0};
}

Eigen::Vector2d CameraModel::project(const Eigen::Vector3d& p_c, Eigen::Matrix<double, 2, 3>* J_uv_p) const {
  if (!(p_c.z() > 0.0)) {
    if (J_uv_p) J_uv_p->setConstant(kNaN);
    return {kNaN, kNaN};
  }
  const double iz = 1.0 / p_c.z();
  const Eigen::Vector2d x_n(p_c.x() * iz, p_c.y() * iz);
  Eigen::Matrix2d Jd;
  const Eigen::Vector2d d = distort(x_n, J_uv_p ? &Jd : nullptr);
  if (J_uv_p) {
    Eigen::Matrix<double, 2, 3> Jn;
    Jn << iz, 0.0, -x_n.x() * iz, 0.0, iz, -x_n.y() * iz;
    Eigen::Matrix2d F = Eigen::Matrix2d::Zero();
    F(0, 0) = fx_;
    F(1, 1) = fy_;
    *J_uv_p = F * Jd * Jn;
  }
  return {fx_ * d.x() + cx_, fy_ * d.y() + cy_};
}

CameraModel CameraModel::scaled(double factor) const {
  if (!(std::isfinite(factor) && factor > 0.0)) {
    std::ostringstream s;
    s << "scale factor " << factor << " (expected finite and > 0)";
    fail(s.str());
  }
  const int w = std::max(1, static_cast<int>(std::lround(width_ * factor)));
  const int h = std::max(1, static_cast<int>(std::lround(height_ * factor)));
  // The per-axis factor cv::resize actually applies for this output size.
  const double sx = static_cast<double>(w) / width_;
  const double sy = static_cast<double>(h) / height_;
  std::vector<double> c = coeffs_;
  if (model_ == DistortionModel::Radtan && c.size() == 5 && c[4] == 0.0) c.pop_back();
  return CameraModel(w, h, fx_ * sx, fy_ * sy, sx * (cx_ + 0.5) - 0.5, sy * (cy_ + 0.5) - 0.5, model_, c);
}

bool CameraModel::in_image(const Eigen::Vector2d& uv, double border) const {
  return std::isfinite(uv.x()) && std::isfinite(uv.y()) && uv.x() >= border && uv.y() >= border &&
         uv.x() <= width_ - 1 - border && uv.y() <= height_ - 1 - border;
}

}  // namespace crvios::core
