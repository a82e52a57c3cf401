#include "crvios/host/sim/calibration_error.hpp"

#include "crvios/host/sim/rng.hpp"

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

}  // namespace

CalibrationErrorOptions CalibrationErrorOptions::none() {
  CalibrationErrorOptions o;
  o.focal_px = o.principal_px = o.distortion = o.rotation_deg = o.translation_mm = o.baseline_mm =
      o.stereo_rotation_deg = 0;
  return o;
}

Calibration perturb_calibration(const Calibration& truth, const CalibrationErrorOptions& o, uint64_t seed) {
  Calibration c = truth;
  Rng rng(stream_id(seed, 0xCA1Bu));
  for (CameraCalibration& cam : c.cameras) {
    cam.fx += o.focal_px * rng.gaussian();
    cam.fy += o.focal_px * rng.gaussian();
    cam.cx += o.principal_px * rng.gaussian();
    cam.cy += o.principal_px * rng.gaussian();
    for (size_t k = 0; k < cam.distortion_coefficients.size(); ++k) {
      // radtan k1 k2 p1 p2 [k3], equidistant k1..k4: tangential terms are
      // an order of magnitude better determined.
      const bool tangential = cam.distortion == Distortion::Radtan && (k == 2 || k == 3);
      cam.distortion_coefficients[k] += (tangential ? 0.1 : 1.0) * o.distortion * rng.gaussian();
    }
  }
  if (c.cameras.empty()) return c;
  const Eigen::Isometry3d cam0_error = small_transform(rng, o.rotation_deg, o.translation_mm * 1e-3);
  const Eigen::Isometry3d stereo_error = small_transform(rng, o.stereo_rotation_deg, o.baseline_mm * 1e-3);
  c.cameras[0].T_b_c = truth.cameras[0].T_b_c * cam0_error;
  for (size_t k = 1; k < c.cameras.size(); ++k) {
    const Eigen::Isometry3d T_c0_ck = truth.cameras[0].T_b_c.inverse() * truth.cameras[k].T_b_c;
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
