#include "crvios/host/sim/calibration_error.hpp"

#include "crvios/host/sim/renderer.hpp"
#include "crvios/host/sim/rng.hpp"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include <cmath>

namespace crvios::sim {

namespace {

Eigen::Vector3d gaussian3(Rng& rng, double sigma) {
  const double x = rng.gaussian(), y = rng.gaussian(), z = rng.gaussian();
  return sigma * Eigen::Vector3d(x, y, z);
}

Eigen::Isometry3d small_transform(Rng& rng, double rotation_deg, double translation_m) {
  const Eigen::Vector3d w = gaussian3(rng, rotation_deg * M_PI / 180.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (w.norm() > 0) T.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  T.translation() = gaussian3(rng, translation_m);
  return T;
}

nlohmann::json transform_error(const Eigen::Isometry3d& truth, const Eigen::Isometry3d& written) {
  const Eigen::Isometry3d d = truth.inverse() * written;
  const Eigen::AngleAxisd aa(d.linear());
  return {{"rotation_deg", aa.angle() * 180.0 / M_PI},
          {"translation_mm", (written.translation() - truth.translation()).norm() * 1e3}};
}

constexpr int kCellPx = 16;

/// The true rays of the cell centres of the image (normalized undistorted).
std::vector<Eigen::Vector2d> cell_rays(const core::CameraModel& model) {
  std::vector<Eigen::Vector2d> rays;
  for (int v = kCellPx / 2; v < model.height(); v += kCellPx) {
    for (int u = kCellPx / 2; u < model.width(); u += kCellPx) {
      bool converged = false;
      const Eigen::Vector2d x = model.undistort(model.pixel_to_normalized(Eigen::Vector2d(u, v)), &converged);
      if (converged) rays.push_back(x);
    }
  }
  return rays;
}

core::CameraModel with_coefficients(const CameraCalibration& camera, const std::vector<double>& coefficients) {
  CameraCalibration c = camera;
  c.distortion_coefficients = coefficients;
  return camera_model(c);
}

nlohmann::json distortion_json(const CameraCalibration& t, const CameraCalibration& w) {
  std::vector<double> delta;
  for (size_t k = 0; k < t.distortion_coefficients.size() && k < w.distortion_coefficients.size(); ++k) {
    delta.push_back(w.distortion_coefficients[k] - t.distortion_coefficients[k]);
  }
  if (t.distortion_coefficients.size() != w.distortion_coefficients.size() || t.distortion == Distortion::None) {
    return {{"coefficients", delta}};
  }
  const DisplacementStats s = distortion_displacement(t, w.distortion_coefficients);
  return {{"coefficients", delta}, {"displacement_rms_px", s.rms_px}, {"displacement_max_px", s.max_px}};
}

/// The rotation R (camera frame) that best maps the rays the written camera
/// gives the cell centres onto the true rays of the same pixels (Wahba's
/// problem by SVD). A calibration estimates a camera pose per target view
/// and the camera-IMU rotation from the cameras' rotations, so a principal
/// point error, which turns every ray by about the same angle, ends up in
/// the estimated rotations instead of in the residuals; writing
/// T_b_c_true * R (up to the drawn rotation error) is what such a
/// calibration reports.
Eigen::Matrix3d absorbed_rotation(const CameraCalibration& truth, const CameraCalibration& written) {
  const core::CameraModel t = camera_model(truth), w = camera_model(written);
  Eigen::Matrix3d B = Eigen::Matrix3d::Zero();
  for (int v = kCellPx / 2; v < t.height(); v += kCellPx) {
    for (int u = kCellPx / 2; u < t.width(); u += kCellPx) {
      const Eigen::Vector2d uv(u, v);
      B += t.unproject(uv).normalized() * w.unproject(uv).normalized().transpose();
    }
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace

DisplacementStats distortion_displacement(const CameraCalibration& truth, const std::vector<double>& coefficients) {
  const core::CameraModel t = camera_model(truth), w = with_coefficients(truth, coefficients);
  DisplacementStats s;
  const std::vector<Eigen::Vector2d> rays = cell_rays(t);
  if (rays.empty()) return s;
  double sum = 0;
  for (const Eigen::Vector2d& x : rays) {
    const double d = (w.normalized_to_pixel(x) - t.normalized_to_pixel(x)).norm();
    sum += d * d;
    s.max_px = std::max(s.max_px, d);
  }
  s.rms_px = std::sqrt(sum / static_cast<double>(rays.size()));
  return s;
}

std::vector<double> distortion_error(const CameraCalibration& truth, double rms_px, uint64_t seed) {
  const size_t n = truth.distortion_coefficients.size();
  if (n == 0 || truth.distortion == Distortion::None || rms_px <= 0) return std::vector<double>(n, 0.0);
  const core::CameraModel model = camera_model(truth);
  const std::vector<Eigen::Vector2d> rays = cell_rays(model);
  // The pixel positions are linear in the coefficients' error at this size:
  // forward differences with a step far below any error drawn.
  constexpr double kStep = 1e-7;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  std::vector<core::CameraModel> stepped;
  for (size_t k = 0; k < n; ++k) {
    std::vector<double> c = truth.distortion_coefficients;
    c[k] += kStep;
    stepped.push_back(with_coefficients(truth, c));
  }
  Eigen::MatrixXd J(2, static_cast<Eigen::Index>(n));
  for (const Eigen::Vector2d& x : rays) {
    const Eigen::Vector2d uv = model.normalized_to_pixel(x);
    for (size_t k = 0; k < n; ++k) J.col(static_cast<Eigen::Index>(k)) = (stepped[k].normalized_to_pixel(x) - uv) / kStep;
    G += J.transpose() * J;
  }
  G /= static_cast<double>(rays.size());
  const Eigen::LLT<Eigen::MatrixXd> llt(G);
  if (llt.info() != Eigen::Success) return std::vector<double>(n, 0.0);
  // delta = s L^-T g has covariance s^2 (L L^T)^-1 = s^2 G^-1.
  Rng rng(stream_id(seed, 0xD157u));
  Eigen::VectorXd g(static_cast<Eigen::Index>(n));
  for (size_t k = 0; k < n; ++k) g(static_cast<Eigen::Index>(k)) = rng.gaussian();
  const double s = rms_px / std::sqrt(static_cast<double>(n));
  const Eigen::VectorXd delta = s * llt.matrixU().solve(g);
  return std::vector<double>(delta.data(), delta.data() + n);
}

CalibrationErrorOptions CalibrationErrorOptions::none() {
  CalibrationErrorOptions o;
  o.focal_px = o.principal_px = o.distortion_px = o.rotation_deg = o.translation_mm = o.baseline_mm =
      o.stereo_rotation_deg = 0;
  return o;
}

Calibration perturb_calibration(const Calibration& truth, const CalibrationErrorOptions& o, uint64_t seed) {
  Calibration c = truth;
  Rng rng(stream_id(seed, 0xCA1Bu));
  for (size_t i = 0; i < c.cameras.size(); ++i) {
    CameraCalibration& cam = c.cameras[i];
    cam.fx += o.focal_px * rng.gaussian();
    cam.fy += o.focal_px * rng.gaussian();
    cam.cx += o.principal_px * rng.gaussian();
    cam.cy += o.principal_px * rng.gaussian();
    // The distortion error has its own stream; these draws stand where the
    // per-coefficient draws were, so the other errors of a seed stay what
    // earlier sequences were written with.
    for (size_t k = 0; k < cam.distortion_coefficients.size(); ++k) rng.gaussian();
    const std::vector<double> d = distortion_error(truth.cameras[i], o.distortion_px, stream_id(seed, i));
    for (size_t k = 0; k < d.size(); ++k) cam.distortion_coefficients[k] += d[k];
  }
  if (c.cameras.empty()) return c;
  const Eigen::Isometry3d cam0_error = small_transform(rng, o.rotation_deg, o.translation_mm * 1e-3);
  const Eigen::Isometry3d stereo_error = small_transform(rng, o.stereo_rotation_deg, o.baseline_mm * 1e-3);
  // Each camera's frame as its written intrinsics see it: the true frame
  // turned by the rotation the calibration absorbed (absorbed_rotation). The
  // drawn errors are errors of these frames, so what the written rig gets
  // wrong about a ray's direction in the body frame is rotation_deg
  // (camera-IMU) and stereo_rotation_deg (between the cameras), whatever the
  // intrinsics' errors.
  std::vector<Eigen::Isometry3d> T_b_seen(c.cameras.size());
  for (size_t k = 0; k < c.cameras.size(); ++k) {
    T_b_seen[k] = truth.cameras[k].T_b_c;
    const CameraCalibration &t = truth.cameras[k], &w = c.cameras[k];
    const bool same_intrinsics = t.fx == w.fx && t.fy == w.fy && t.cx == w.cx && t.cy == w.cy &&
                                 t.distortion_coefficients == w.distortion_coefficients;
    if (o.absorb_ray_rotation && !same_intrinsics) T_b_seen[k].linear() = T_b_seen[k].linear() * absorbed_rotation(truth.cameras[k], c.cameras[k]);
  }
  c.cameras[0].T_b_c = T_b_seen[0] * cam0_error;
  for (size_t k = 1; k < c.cameras.size(); ++k) {
    const Eigen::Isometry3d T_c0_ck = T_b_seen[0].inverse() * T_b_seen[k];
    c.cameras[k].T_b_c = c.cameras[0].T_b_c * (T_c0_ck * stereo_error);
  }
  return c;
}

nlohmann::json calibration_error_json(const Calibration& truth, const Calibration& written) {
  nlohmann::json cams = nlohmann::json::array();
  for (size_t k = 0; k < truth.cameras.size() && k < written.cameras.size(); ++k) {
    const CameraCalibration &t = truth.cameras[k], &w = written.cameras[k];
    nlohmann::json j{{"name", t.name},
                     {"true", {{"fx", t.fx}, {"fy", t.fy}, {"cx", t.cx}, {"cy", t.cy},
                               {"distortion", t.distortion_coefficients},
                               {"T_b_c", std::vector<double>(t.T_b_c.matrix().data(), t.T_b_c.matrix().data() + 16)}}},
                     {"error", {{"fx", w.fx - t.fx}, {"fy", w.fy - t.fy}, {"cx", w.cx - t.cx}, {"cy", w.cy - t.cy}}},
                     {"distortion_error", distortion_json(t, w)},
                     {"T_b_c_error", transform_error(t.T_b_c, w.T_b_c)}};
    if (k > 0) {
      const Eigen::Isometry3d t01 = truth.cameras[0].T_b_c.inverse() * t.T_b_c;
      const Eigen::Isometry3d w01 = written.cameras[0].T_b_c.inverse() * w.T_b_c;
      j["T_c0_c_error"] = transform_error(t01, w01);
      j["baseline_error_mm"] = (w01.translation().norm() - t01.translation().norm()) * 1e3;
    }
    cams.push_back(j);
  }
  return {{"cameras", cams}, {"note", "T_b_c matrices column-major; error = written - true"}};
}

}  // namespace crvios::sim
