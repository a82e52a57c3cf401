// The parts of the realistic camera that are not ray casting: ceiling-light
// shading, auto-exposure steps, velocity-based motion blur and vignetting.
// Each is a pure function of its inputs (and the seed), so frames rendered on
// any thread in any order are the same.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <vector>

namespace crvios::sim {

struct CameraRays;  // renderer.hpp

/// Point lights on the ceiling of a box room: irradiance at a surface point
/// = ambient + (1 - ambient) * scale * sum over lights of cos(incidence) *
/// (h / d)^2, h = the lights' height above the floor, scale such that the
/// floor at the room's centre gets 1; no shadows; clamped to max_irradiance.
struct Lighting {
  std::vector<Eigen::Vector3f> lights;
  float ambient = 0.45f;
  float height2 = 9.0f;
  float max_irradiance = 1.6f;
  float scale = 1.0f;
  /// A grid of lights ~3 m apart, 0.2 m below the ceiling of the room.
  static Lighting ceiling_grid(const Eigen::AlignedBox3d& room, float ambient);
  /// x: surface point; axis: its normal axis; the normal faces from x
  /// towards `seen_from`.
  float irradiance(const Eigen::Vector3f& x, int axis, const Eigen::Vector3f& seen_from) const;
  /// The lights' part alone (scale included).
  float direct(const Eigen::Vector3f& x, int axis, const Eigen::Vector3f& seen_from) const;
};

/// Auto-exposure as a camera does it: the exposure level moves in discrete
/// steps (x ratio) at random instants (Poisson, rate_hz), bounded to
/// +-max_steps; independent per camera. level(t) is the brightness and
/// exposure-time factor at t.
class ExposureSteps {
 public:
  ExposureSteps() = default;
  ExposureSteps(double t_begin, double t_end, double ratio, double rate_hz, int max_steps, uint64_t seed);
  double factor(double t) const;

 private:
  std::vector<double> times_;
  std::vector<int> steps_;
  double ratio_ = 1.0;
};

/// Motion blur of one sharp render: each pixel averages the sharp image
/// along its own image motion over the exposure, computed from its depth
/// (distance along the unit ray, 0 = nothing hit) and the camera's angular
/// velocity omega_c and velocity v_c (camera frame). Cost ~ blur length per
/// pixel, against one full render per sub-frame for supersampling.
void velocity_blur(const cv::Mat& sharp, const cv::Mat& depth, const CameraRays& rays, const Eigen::Vector3d& omega_c,
                   const Eigen::Vector3d& v_c, double fx, double fy, double exposure_s, int max_samples, cv::Mat& out);

/// Per-pixel vignetting gain 1 - strength * (r / r_corner)^2, r = distance
/// from the principal point.
std::vector<float> vignetting_gain(int width, int height, double cx, double cy, double strength);

}  // namespace crvios::sim
