#include "synthetic.hpp"

#include <crvios/core/camera/camera_model.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <tuple>

namespace crvios::conformance {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRestS = 1.0;
constexpr double kRampS = 0.5;
constexpr double kRateMax = 0.3;  // rad/s
// Horizontal sways of the IMU after the rest: x = A (1 - cos(w tau)).
constexpr double kSwayX = 0.25, kOmegaX = kPi;             // m, rad/s: 0.5 m, 2.5 m/s^2 peak
constexpr double kSwayY = 0.15, kOmegaY = 2.0 * kPi * 0.35;  // 0.3 m, 0.7 m/s^2 peak
constexpr double kCeilingM = 2.5;  // height of the textured ceiling above the IMU at rest
constexpr double kCellM = 0.06;    // texture block on the ceiling (~11 px at 2.5 m)

double yaw_rate(double t) {
  const double tau = t - kRestS;
  if (tau <= 0) return 0;
  if (tau >= kRampS) return kRateMax;
  return kRateMax * 0.5 * (1.0 - std::cos(kPi * tau / kRampS));
}

double yaw(double t) {
  const double tau = t - kRestS;
  if (tau <= 0) return 0;
  const double ramp = std::min(tau, kRampS);
  double angle = 0.5 * kRateMax * (ramp - kRampS / kPi * std::sin(kPi * ramp / kRampS));
  if (tau > kRampS) angle += kRateMax * (tau - kRampS);
  return angle;
}

double sway(double amplitude, double omega, double t) {
  const double tau = t - kRestS;
  return tau <= 0 ? 0.0 : amplitude * (1.0 - std::cos(omega * tau));
}

double sway_accel(double amplitude, double omega, double t) {
  const double tau = t - kRestS;
  return tau <= 0 ? 0.0 : amplitude * omega * omega * std::cos(omega * tau);
}

uint32_t hash3(int32_t x, int32_t y, uint64_t seed) {
  uint64_t h = seed * 0x9E3779B97F4A7C15ull ^ (static_cast<uint64_t>(static_cast<uint32_t>(x)) << 32) ^
               static_cast<uint32_t>(y);
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ull;
  h ^= h >> 33;
  return static_cast<uint32_t>(h);
}

/// One rendered image of the process-wide cache (see prerender()).
struct CachedImage {
  crvios_camera_calibration camera;
  std::vector<uint8_t> pixels;
};
using CacheKey = std::tuple<uint64_t, uint32_t, size_t>;  // seed, camera, frame index

std::map<CacheKey, CachedImage>& image_cache() {
  static std::map<CacheKey, CachedImage> cache;
  return cache;
}

/// crvios_camera_calibration has no padding (six uint32_t, then doubles).
bool same_camera(const crvios_camera_calibration& a, const crvios_camera_calibration& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

const CachedImage* cached_image(uint64_t seed, uint32_t camera, size_t index, const crvios_camera_calibration& cam) {
  const auto& cache = image_cache();
  const auto it = cache.find({seed, camera, index});
  return it != cache.end() && same_camera(it->second.camera, cam) ? &it->second : nullptr;
}

}  // namespace

SyntheticStream::SyntheticStream(const crvios_calibration& calibration, double duration_s, uint64_t seed)
    : calibration_(calibration), seed_(seed) {
  // A EuRoC-like epoch time, so that 32-bit truncation of t_ns shows.
  t0_ns_ = 1403715273262142976LL;
  const double imu_rate = calibration.imu.rate_hz > 0 ? calibration.imu.rate_hz : 200.0;
  const double cam_rate =
      calibration.camera_count > 0 && calibration.cameras[0].rate_hz > 0 ? calibration.cameras[0].rate_hz : 20.0;
  const double g = calibration.imu.gravity_magnitude > 0 ? calibration.imu.gravity_magnitude : 9.81;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double sigma_g = calibration.imu.gyro_noise_density * std::sqrt(imu_rate);
  const double sigma_a = calibration.imu.accel_noise_density * std::sqrt(imu_rate);

  const auto imu_count = static_cast<size_t>(std::floor(duration_s * imu_rate)) + 1;
  for (size_t k = 0; k < imu_count; ++k) {
    const double t = static_cast<double>(k) / imu_rate;
    crvios_imu_sample s{};
    s.struct_size = sizeof s;
    s.t_ns = t0_ns_ + static_cast<int64_t>(std::llround(t * 1e9));
    // Rotation about the gravity axis and horizontal acceleration: the
    // specific force is R_w_i^T (a_w + g z) with R_w_i = Rz(yaw).
    const double ax = sway_accel(kSwayX, kOmegaX, t), ay = sway_accel(kSwayY, kOmegaY, t);
    const double c = std::cos(yaw(t)), sn = std::sin(yaw(t));
    s.gyro_i[0] = sigma_g * normal(rng);
    s.gyro_i[1] = sigma_g * normal(rng);
    s.gyro_i[2] = yaw_rate(t) + sigma_g * normal(rng);
    s.accel_i[0] = c * ax + sn * ay + sigma_a * normal(rng);
    s.accel_i[1] = -sn * ax + c * ay + sigma_a * normal(rng);
    s.accel_i[2] = g + sigma_a * normal(rng);
    imu_.push_back(s);
  }
  // Frames start after the first IMU sample so that an estimator always has
  // inertial data before its first image.
  for (double t = 0.5 / cam_rate; t <= duration_s; t += 1.0 / cam_rate) {
    frame_times_.push_back(t0_ns_ + static_cast<int64_t>(std::llround(t * 1e9)));
    frame_yaw_.push_back(yaw(t));
    frame_xy_.push_back({sway(kSwayX, kOmegaX, t), sway(kSwayY, kOmegaY, t)});
  }
  size_t i = 0, f = 0;
  while (i < imu_.size() || f < frame_times_.size()) {
    if (f >= frame_times_.size() || (i < imu_.size() && imu_[i].t_ns <= frame_times_[f]))
      items_.push_back({false, i++});
    else
      items_.push_back({true, f++});
  }
  const uint32_t cams = std::min<uint32_t>(calibration.camera_count, CRVIOS_MAX_CAMERAS);
  pixels_.resize(cams);
  rays_.resize(cams);
  images_.resize(cams);
}

void SyntheticStream::render(size_t index, uint32_t camera, std::vector<uint8_t>& out) {
  const crvios_camera_calibration& cam = calibration_.cameras[camera];
  const uint32_t w = cam.width, h = cam.height;
  std::vector<float>& rays = rays_[camera];
  if (rays.empty()) {
    // Through the calibrated model (distortion included), so that the
    // estimator's own undistortion sees a consistent geometry. Undistorted
    // on a grid every kStep pixels and interpolated bilinearly in between
    // (the map is smooth; per-pixel iterative undistortion took seconds
    // under the sanitizers, longer than a check's time limit).
    constexpr uint32_t kStep = 8;
    const core::CameraModel model = core::CameraModel::from_abi(cam);
    const uint32_t gw = w / kStep + 2, gh = h / kStep + 2;
    std::vector<Eigen::Vector2d> grid(static_cast<size_t>(gw) * gh);
    for (uint32_t j = 0; j < gh; ++j)
      for (uint32_t i = 0; i < gw; ++i)
        grid[static_cast<size_t>(j) * gw + i] = model.pixel_to_normalized(Eigen::Vector2d(i * kStep, j * kStep));
    rays.resize(static_cast<size_t>(w) * h * 2);
    for (uint32_t v = 0; v < h; ++v)
      for (uint32_t u = 0; u < w; ++u) {
        const uint32_t i = u / kStep, j = v / kStep;
        const double a = static_cast<double>(u % kStep) / kStep, b = static_cast<double>(v % kStep) / kStep;
        const Eigen::Vector2d n = (1 - a) * (1 - b) * grid[static_cast<size_t>(j) * gw + i] +
                                  a * (1 - b) * grid[static_cast<size_t>(j) * gw + i + 1] +
                                  (1 - a) * b * grid[static_cast<size_t>(j + 1) * gw + i] +
                                  a * b * grid[static_cast<size_t>(j + 1) * gw + i + 1];
        rays[(static_cast<size_t>(v) * w + u) * 2] = static_cast<float>(n.x());
        rays[(static_cast<size_t>(v) * w + u) * 2 + 1] = static_cast<float>(n.y());
      }
  }
  Eigen::Matrix4d T_i_c_m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T_i_c_m(r, c) = cam.T_i_c[4 * r + c];
  const Eigen::Matrix3d R_w_i = Eigen::AngleAxisd(frame_yaw_[index], Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d p_w_i(frame_xy_[index][0], frame_xy_[index][1], 0.0);
  const Eigen::Matrix3d R_w_c = R_w_i * T_i_c_m.block<3, 3>(0, 0);
  const Eigen::Vector3d p_w_c = R_w_i * T_i_c_m.block<3, 1>(0, 3) + p_w_i;
  out.assign(static_cast<size_t>(w) * h, 0);
  // Written out rather than R_w_c * ray: under the sanitizers Eigen's small
  // products are not inlined, and this loop runs for every pixel.
  const double* R = R_w_c.data();  // column-major
  for (size_t k = 0; k < static_cast<size_t>(w) * h; ++k) {
    const double rx = rays[2 * k], ry = rays[2 * k + 1];
    const double dx = R[0] * rx + R[3] * ry + R[6], dy = R[1] * rx + R[4] * ry + R[7], dz = R[2] * rx + R[5] * ry + R[8];
    if (dz <= 1e-6) continue;  // looks below the horizon: black
    const double s = (kCeilingM - p_w_c.z()) / dz;
    const double x = (p_w_c.x() + s * dx) / kCellM, y = (p_w_c.y() + s * dy) / kCellM;
    const auto bx = static_cast<int32_t>(std::floor(x));
    const auto by = static_cast<int32_t>(std::floor(y));
    const uint32_t hv = hash3(bx, by, seed_);
    // Blocks of random grey with a finer checker inside every other one:
    // corners at two scales.
    int value = 30 + static_cast<int>(hv % 196);
    if ((hv >> 8) & 1) {
      const auto fx = static_cast<int32_t>(std::floor(x * 3.0));
      const auto fy = static_cast<int32_t>(std::floor(y * 3.0));
      if (((fx + fy) & 1) != 0) value = 255 - value;
    }
    out[k] = static_cast<uint8_t>(value);
  }
}

const crvios_frame& SyntheticStream::frame(size_t index) {
  const uint32_t cams = static_cast<uint32_t>(images_.size());
  for (uint32_t k = 0; k < cams; ++k) {
    const CachedImage* cached = cached_image(seed_, k, index, calibration_.cameras[k]);
    if (cached == nullptr) render(index, k, pixels_[k]);
    crvios_image& im = images_[k];
    im = crvios_image{};
    im.struct_size = sizeof im;
    im.width = calibration_.cameras[k].width;
    im.height = calibration_.cameras[k].height;
    im.stride_bytes = im.width;
    im.pixel_format = CRVIOS_PIXEL_GRAY8;
    im.camera_index = k;
    im.data = cached != nullptr ? cached->pixels.data() : pixels_[k].data();
  }
  frame_ = crvios_frame{};
  frame_.struct_size = sizeof frame_;
  frame_.image_count = cams;
  frame_.t_ns = frame_times_[index];
  frame_.images = images_.data();
  return frame_;
}

void SyntheticStream::prerender(const crvios_calibration& calibration, double duration_s, uint64_t seed) {
  SyntheticStream s(calibration, duration_s, seed);
  auto& cache = image_cache();
  for (size_t f = 0; f < s.frame_times_.size(); ++f)
    for (uint32_t k = 0; k < static_cast<uint32_t>(s.images_.size()); ++k) {
      if (cached_image(seed, k, f, calibration.cameras[k]) != nullptr) continue;
      CachedImage image{calibration.cameras[k], {}};
      s.render(f, k, image.pixels);
      cache[{seed, k, f}] = std::move(image);
    }
}

}  // namespace crvios::conformance
