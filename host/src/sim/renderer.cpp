#include "crvios/host/sim/renderer.hpp"

#include "crvios/host/error.hpp"
#include "crvios/host/sim/rng.hpp"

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
                   cv::Mat& accum, int row_begin, int row_end) {
  const Eigen::Matrix3f R = T_w_c.linear().cast<float>();
  const Eigen::Vector3f o = T_w_c.translation().cast<float>();
  const std::vector<int> candidates =
      scene.objects_in_cone(T_w_c.translation(), T_w_c.linear().col(2), rays.max_off_axis + 0.01);
  Hit hit;
  for (int r = row_begin; r < row_end; ++r) {
    float* out = accum.ptr<float>(r);
    const size_t base = static_cast<size_t>(r) * static_cast<size_t>(rays.width);
    for (int c = 0; c < rays.width; ++c) {
      const Eigen::Vector3f d = R * rays.ray[base + static_cast<size_t>(c)];
      if (scene.intersect(o, d, hit, candidates.data(), candidates.size())) out[c] += weight * scene.shade(hit, rays.angle[base + static_cast<size_t>(c)]);
    }
  }
}

FrameRenderer::FrameRenderer(const Scene& scene, const Calibration& calibration, const core::Trajectory& trajectory,
                             const ImageEffects& effects, uint64_t seed)
    : scene_(scene), calibration_(calibration), trajectory_(trajectory), effects_(effects), seed_(seed) {
  for (const auto& cam : calibration.cameras) rays_.emplace_back(cam);
  Rng rng(stream_id(seed, 0xE7905u));
  for (double& p : phase_) p = rng.uniform(0.0, 2.0 * M_PI);
}

Eigen::Isometry3d FrameRenderer::camera_pose(size_t cam, double t) const {
  const double tc = std::clamp(t, trajectory_.t_begin(), trajectory_.t_end());
  Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
  T_w_b.linear() = trajectory_.orientation(tc).toRotationMatrix();
  T_w_b.translation() = trajectory_.position(tc);
  return T_w_b * calibration_.cameras.at(cam).T_b_c;
}

double FrameRenderer::gain(size_t cam, double t) const {
  double g = effects_.base_gain;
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
  if (!effects_.motion_blur) return 1;
  // Image motion over the exposure: rotation (f * |omega| T) plus
  // translation seen at 1 m, sampled every pixel.
  const core::BodyState s = trajectory_.state(std::clamp(t, trajectory_.t_begin(), trajectory_.t_end()));
  const double f = calibration_.cameras.at(cam).fx;
  const double px = f * effects_.exposure_time_s * (s.omega_b.norm() + s.v_w_b.norm() / 1.0);
  return std::clamp(static_cast<int>(std::ceil(px)), 1, effects_.max_blur_samples);
}

cv::Mat FrameRenderer::render(size_t cam, double t, uint64_t frame_index) const {
  const CameraRays& rays = rays_.at(cam);
  cv::Mat accum(rays.height, rays.width, CV_32F, cv::Scalar(0));
  const int n = blur_samples(cam, t);
  const double T = effects_.motion_blur ? effects_.exposure_time_s : 0.0;
  for (int j = 0; j < n; ++j) {
    const double tj = t - 0.5 * T + (j + 0.5) * T / n;
    render_albedo(scene_, rays, camera_pose(cam, tj), 1.0f / static_cast<float>(n), accum, 0, rays.height);
  }
  const float scale = static_cast<float>(255.0 * gain(cam, t));
  cv::Mat out(rays.height, rays.width, CV_8U);
  Rng noise(stream_id(seed_, 0x401CEu, frame_index, cam));
  for (int r = 0; r < rays.height; ++r) {
    const float* in = accum.ptr<float>(r);
    uint8_t* o = out.ptr<uint8_t>(r);
    for (int c = 0; c < rays.width; ++c) {
      double v = static_cast<double>(in[c] * scale);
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
