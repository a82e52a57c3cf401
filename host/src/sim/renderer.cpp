#include "crvios/host/sim/renderer.hpp"

#include "crvios/host/error.hpp"
#include "crvios/host/sim/rng.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace crvios::sim {

core::CameraModel camera_model(const CameraCalibration& camera) {
  const core::DistortionModel model = camera.distortion == Distortion::Radtan        ? core::DistortionModel::Radtan
                                        : camera.distortion == Distortion::Equidistant ? core::DistortionModel::Equidistant
                                                                                       : core::DistortionModel::None;
  try {
    return core::CameraModel(camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy, model,
                               camera.distortion_coefficients);
  } catch (const std::invalid_argument& e) {
    throw InputError("calibration of " + (camera.name.empty() ? std::string("a camera") : camera.name) + ": " +
                     e.what());
  }
}

CameraRays::CameraRays(const CameraCalibration& camera) : width(camera.width), height(camera.height) {
  const core::CameraModel model = camera_model(camera);
  // unproject() gives the ray (x, y, 1); the renderer wants unit bearings
  // (pixel footprints are angles between them).
  const auto n = static_cast<size_t>(width) * static_cast<size_t>(height);
  ray.resize(n);
  angle.resize(n);
  std::vector<Eigen::Vector3d> row_above(static_cast<size_t>(width) + 1);
  for (int c = 0; c <= width; ++c) row_above[static_cast<size_t>(c)] = model.unproject({c - 0.5, -0.5}).normalized();
  for (int r = 0; r < height; ++r) {
    std::vector<Eigen::Vector3d> row_below(static_cast<size_t>(width) + 1);
    for (int c = 0; c <= width; ++c) row_below[static_cast<size_t>(c)] = model.unproject({c - 0.5, r + 0.5}).normalized();
    for (int c = 0; c < width; ++c) {
      const size_t i = static_cast<size_t>(r) * static_cast<size_t>(width) + static_cast<size_t>(c);
      const Eigen::Vector3d bearing =
          model.unproject({static_cast<double>(c), static_cast<double>(r)}).normalized();
      ray[i] = bearing.cast<float>();
      max_off_axis = std::max(max_off_axis, std::acos(std::clamp(bearing.z(), -1.0, 1.0)));
      // Solid angle of the pixel from its corner bearings -> mean side angle.
      const Eigen::Vector3d& a = row_above[static_cast<size_t>(c)];
      const Eigen::Vector3d& b = row_above[static_cast<size_t>(c) + 1];
      const Eigen::Vector3d& d = row_below[static_cast<size_t>(c)];
      const double side_u = std::acos(std::clamp(a.dot(b), -1.0, 1.0));
      const double side_v = std::acos(std::clamp(a.dot(d), -1.0, 1.0));
      angle[i] = static_cast<float>(std::sqrt(side_u * side_v));
    }
    row_above.swap(row_below);
  }
}

void render_albedo(const Scene& scene, const CameraRays& rays, const Eigen::Isometry3d& T_w_c, float weight,
                   cv::Mat& accum, int row_begin, int row_end, const Lighting* lighting, cv::Mat* depth,
                   float lod_bias) {
  const Eigen::Matrix3f R = T_w_c.linear().cast<float>();
  const Eigen::Vector3f o = T_w_c.translation().cast<float>();
  const std::vector<int> candidates =
      scene.objects_in_cone(T_w_c.translation(), T_w_c.linear().col(2), rays.max_off_axis + 0.01);
  Hit hit;
  for (int r = row_begin; r < row_end; ++r) {
    float* out = accum.ptr<float>(r);
    float* z = depth ? depth->ptr<float>(r) : nullptr;
    const size_t base = static_cast<size_t>(r) * static_cast<size_t>(rays.width);
    for (int c = 0; c < rays.width; ++c) {
      // R * ray written out, summed in the order of Eigen's unrolled
      // reduction, a + (b + c), so that the floats are the same: the
      // sanitizer build does not inline Eigen's small products, and this
      // runs for every pixel of every blur sample.
      const Eigen::Vector3f& b = rays.ray[base + static_cast<size_t>(c)];
      const Eigen::Vector3f d(R(0, 0) * b.x() + (R(0, 1) * b.y() + R(0, 2) * b.z()),
                              R(1, 0) * b.x() + (R(1, 1) * b.y() + R(1, 2) * b.z()),
                              R(2, 0) * b.x() + (R(2, 1) * b.y() + R(2, 2) * b.z()));
      if (!scene.intersect(o, d, hit, candidates.data(), candidates.size())) {
        if (z) z[c] = 0;
        continue;
      }
      float value = weight * scene.shade(hit, rays.angle[base + static_cast<size_t>(c)], lod_bias);
      if (lighting) value *= lighting->irradiance(o + hit.t * d, hit.axis, o);
      out[c] += value;
      if (z) z[c] = hit.t;
    }
  }
}

FrameRenderer::FrameRenderer(const Scene& scene, const Calibration& calibration, const core::Trajectory& trajectory,
                             const ImageEffects& effects, uint64_t seed)
    : scene_(scene), calibration_(calibration), trajectory_(trajectory), effects_(effects), seed_(seed) {
  for (const auto& cam : calibration.cameras) rays_.emplace_back(cam);
  Rng rng(stream_id(seed, 0xE7905u));
  for (double& p : phase_) p = rng.uniform(0.0, 2.0 * M_PI);
  if (effects_.lighting) lighting_ = Lighting::ceiling_grid(scene.room(), effects_.ambient);
  for (size_t k = 0; k < calibration.cameras.size(); ++k) {
    const CameraCalibration& cam = calibration.cameras[k];
    exposure_.emplace_back(trajectory.t_begin(), trajectory.t_end(), effects_.exposure_step_ratio,
                           effects_.exposure_steps ? effects_.exposure_step_rate_hz : 0.0, effects_.exposure_max_steps,
                           stream_id(seed, 0xAE57u, k));
    vignette_.push_back(effects_.vignetting > 0 ? vignetting_gain(cam.width, cam.height, cam.cx, cam.cy, effects_.vignetting)
                                                : std::vector<float>());
  }
}

ImageEffects ImageEffects::realistic() {
  ImageEffects e;
  e.motion_blur = e.velocity_blur = e.sensor_noise = e.auto_exposure = e.lighting = true;
  e.exposure_time_s = 0.006;
  e.base_gain = 0.75;
  // Measured on the real V1_01_micro cam0 (rig at rest): the variance of
  // consecutive-frame differences / 2 in flat regions grows linearly with
  // the grey level, 0.9 DN^2 at 45, 2.3 at 145, 4.4 at 245 (quantization's
  // 1/12 included), and is spatially white (neighbour correlation < 0.08).
  e.read_noise_dn = 0.5;
  e.shot_noise_dn_per_dn = 0.015;
  e.cam1_sensitivity = 0.9;
  e.max_blur_samples = 16;
  e.vignetting = 0.3;
  // Real V1_01 edges of dark tape on the carpet rise 10-90 % over 1.4 px
  // along their normal: a Gaussian of sigma 0.55 px in all, of which the
  // pixel's own aperture (1 px box, sigma 0.29) is part; the renderer
  // point-samples geometry, so the blur stands for both.
  e.optics_blur_px = 0.5;
  // Trilinear lookup at lod = log2(footprint) filters a texture with
  // sigma ~0.5 footprint (the level's box, then its bilinear tent): nearly
  // twice a pixel's box (0.29). 2^-0.75 = 0.59 brings it to the box, the
  // lens blur above then acting on it as on geometry.
  e.texture_lod_bias = -0.75;
  return e;
}

double FrameRenderer::auto_exposure_factor(double raw_mean, size_t cam, double t) const {
  if (!effects_.auto_exposure || !(raw_mean > 0)) return 1.0;
  // One exposure setting for the rig: cam1's lower sensitivity stays
  // visible, as in the real V1_01 pairs.
  const double sensitivity = cam == 1 ? effects_.cam1_sensitivity : 1.0;
  const double wanted = effects_.ae_target_mean * sensitivity / (255.0 * gain(cam, t) * raw_mean);
  const double steps = std::round(std::log(wanted) / std::log(effects_.exposure_step_ratio));
  const double bounded = std::clamp(steps, -static_cast<double>(effects_.ae_max_steps), static_cast<double>(effects_.ae_max_steps));
  return std::pow(effects_.exposure_step_ratio, bounded);
}

double FrameRenderer::exposure_time(size_t cam, double t) const {
  return effects_.exposure_time_s * exposure_.at(cam).factor(t);
}

Eigen::Isometry3d FrameRenderer::camera_pose(size_t cam, double t) const {
  const double tc = std::clamp(t, trajectory_.t_begin(), trajectory_.t_end());
  Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
  T_w_b.linear() = trajectory_.orientation(tc).toRotationMatrix();
  T_w_b.translation() = trajectory_.position(tc);
  return T_w_b * calibration_.cameras.at(cam).T_b_c;
}

double FrameRenderer::gain(size_t cam, double t) const {
  double g = effects_.base_gain * exposure_.at(cam).factor(t) * (cam == 1 ? effects_.cam1_sensitivity : 1.0);
  if (effects_.exposure_changes) {
    // Auto-exposure-like drift between ~0.5x and ~1.7x, slightly different
    // per camera (the two EuRoC sensors expose independently).
    const double cam_phase = 0.6 * static_cast<double>(cam);
    g *= std::exp(0.35 * std::sin(2 * M_PI * t / 7.3 + phase_[0] + cam_phase) +
                  0.18 * std::sin(2 * M_PI * t / 2.9 + phase_[1]) +
                  0.05 * std::sin(2 * M_PI * t / 0.9 + phase_[2] + cam_phase));
  }
  return g;
}

int FrameRenderer::blur_samples(size_t cam, double t) const {
  if (!effects_.motion_blur || effects_.velocity_blur) return 1;
  // Image motion over the exposure: rotation (f * |omega| T) plus
  // translation seen at 1 m, sampled every pixel.
  const core::BodyState s = trajectory_.state(std::clamp(t, trajectory_.t_begin(), trajectory_.t_end()));
  const double f = calibration_.cameras.at(cam).fx;
  const double px = f * exposure_time(cam, t) * (s.omega_b.norm() + s.v_w_b.norm() / 1.0);
  return std::clamp(static_cast<int>(std::ceil(px)), 1, effects_.max_blur_samples);
}

cv::Mat FrameRenderer::render(size_t cam, double t, uint64_t frame_index) const {
  const CameraRays& rays = rays_.at(cam);
  cv::Mat accum(rays.height, rays.width, CV_32F, cv::Scalar(0));
  const int n = blur_samples(cam, t);
  double T = effects_.motion_blur ? exposure_time(cam, t) : 0.0;
  const Lighting* lighting = effects_.lighting ? &lighting_ : nullptr;
  const std::vector<float>& vignette = vignette_[cam];
  auto raw_mean = [&](const cv::Mat& m) {
    if (vignette.empty()) return cv::mean(m)[0];
    return cv::mean(m.mul(cv::Mat(m.rows, m.cols, CV_32F, const_cast<float*>(vignette.data()))))[0];
  };
  double ae = 1.0;
  if (effects_.motion_blur && effects_.velocity_blur) {
    cv::Mat depth(rays.height, rays.width, CV_32F), sharp(rays.height, rays.width, CV_32F, cv::Scalar(0));
    const Eigen::Isometry3d T_w_c = camera_pose(cam, t);
    render_albedo(scene_, rays, T_w_c, 1.0f, sharp, 0, rays.height, lighting, &depth,
                  static_cast<float>(effects_.texture_lod_bias));
    // The exposure the camera picks for this view sets its blur length.
    ae = auto_exposure_factor(raw_mean(sharp), cam, t);
    T *= ae;
    // Camera velocities in its own frame (the body's rate and the lever arm
    // of the camera on the body); zero outside the trajectory.
    Eigen::Vector3d omega_c = Eigen::Vector3d::Zero(), v_c = Eigen::Vector3d::Zero();
    if (t >= trajectory_.t_begin() && t <= trajectory_.t_end()) {
      const core::BodyState s = trajectory_.state(t);
      const Eigen::Isometry3d& T_b_c = calibration_.cameras.at(cam).T_b_c;
      omega_c = T_b_c.linear().transpose() * s.omega_b;
      const Eigen::Vector3d v_w_c = s.v_w_b + s.q_w_b * s.omega_b.cross(T_b_c.translation());
      v_c = T_w_c.linear().transpose() * v_w_c;
    }
    const CameraCalibration& calib = calibration_.cameras.at(cam);
    velocity_blur(sharp, depth, rays, omega_c, v_c, calib.fx, calib.fy, T, effects_.max_blur_samples, accum);
  } else {
    for (int j = 0; j < n; ++j) {
      const double tj = t - 0.5 * T + (j + 0.5) * T / n;
      render_albedo(scene_, rays, camera_pose(cam, tj), 1.0f / static_cast<float>(n), accum, 0, rays.height, lighting,
                    nullptr, static_cast<float>(effects_.texture_lod_bias));
    }
    ae = auto_exposure_factor(raw_mean(accum), cam, t);
  }
  if (effects_.optics_blur_px > 0) cv::GaussianBlur(accum, accum, cv::Size(0, 0), effects_.optics_blur_px);
  const float scale = static_cast<float>(255.0 * gain(cam, t) * ae);
  cv::Mat out(rays.height, rays.width, CV_8U);
  Rng noise(stream_id(seed_, 0x401CEu, frame_index, cam));
  for (int r = 0; r < rays.height; ++r) {
    const float* in = accum.ptr<float>(r);
    uint8_t* o = out.ptr<uint8_t>(r);
    const float* vig = vignette.empty() ? nullptr : vignette.data() + static_cast<size_t>(r) * static_cast<size_t>(rays.width);
    for (int c = 0; c < rays.width; ++c) {
      double v = static_cast<double>(in[c] * scale * (vig ? vig[c] : 1.0f));
      if (effects_.sensor_noise) {
        const double var = effects_.read_noise_dn * effects_.read_noise_dn + effects_.shot_noise_dn_per_dn * std::max(v, 0.0);
        v += std::sqrt(var) * noise.gaussian();
      }
      o[c] = static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  return out;
}

}  // namespace crvios::sim
