#include "crvios/host/sim/camera_effects.hpp"

#include "crvios/host/sim/renderer.hpp"
#include "crvios/host/sim/rng.hpp"

#include <algorithm>
#include <cmath>

namespace crvios::sim {

Lighting Lighting::ceiling_grid(const Eigen::AlignedBox3d& room, float ambient) {
  Lighting l;
  l.ambient = ambient;
  const Eigen::Vector3d size = room.sizes();
  const int nx = std::max(1, static_cast<int>(std::lround(size.x() / 3.0)));
  const int ny = std::max(1, static_cast<int>(std::lround(size.y() / 3.0)));
  const double z = room.max().z() - 0.2;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      l.lights.emplace_back(static_cast<float>(room.min().x() + (i + 0.5) * size.x() / nx),
                            static_cast<float>(room.min().y() + (j + 0.5) * size.y() / ny), static_cast<float>(z));
  const double h = z - room.min().z();
  l.height2 = static_cast<float>(h * h);
  // Normalized so that the floor below the lights' centre gets 1 from them
  // (the sum over all lights, not one).
  const Eigen::Vector3f centre(static_cast<float>(room.center().x()), static_cast<float>(room.center().y()),
                               static_cast<float>(room.min().z()));
  l.scale = 1.0f;
  l.scale = 1.0f / l.direct(centre, 2, centre + Eigen::Vector3f(0, 0, 1));
  return l;
}

float Lighting::direct(const Eigen::Vector3f& x, int axis, const Eigen::Vector3f& seen_from) const {
  const float side = seen_from[axis] >= x[axis] ? 1.0f : -1.0f;
  float sum = 0;
  for (const Eigen::Vector3f& p : lights) {
    const Eigen::Vector3f to = p - x;
    const float d2 = std::max(to.squaredNorm(), 0.04f);
    const float cos_in = side * to[axis] / std::sqrt(d2);
    if (cos_in > 0) sum += cos_in * height2 / d2;
  }
  return scale * sum;
}

float Lighting::irradiance(const Eigen::Vector3f& x, int axis, const Eigen::Vector3f& seen_from) const {
  return std::min(max_irradiance, ambient + (1.0f - ambient) * direct(x, axis, seen_from));
}

ExposureSteps::ExposureSteps(double t_begin, double t_end, double ratio, double rate_hz, int max_steps,
                             uint64_t seed)
    : ratio_(ratio) {
  Rng rng(seed);
  int step = 0;
  times_.push_back(-1e300);
  steps_.push_back(0);
  if (!(rate_hz > 0)) return;
  for (double t = t_begin - 5.0;;) {
    double u = rng.uniform();
    while (u <= 0) u = rng.uniform();
    t += -std::log(u) / rate_hz;
    if (t > t_end + 5.0) break;
    const int dir = rng.uniform() < 0.5 ? -1 : 1;
    step = std::abs(step + dir) > max_steps ? step - dir : step + dir;
    times_.push_back(t);
    steps_.push_back(step);
  }
}

double ExposureSteps::factor(double t) const {
  if (times_.empty()) return 1.0;
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  const auto k = static_cast<size_t>(std::max<std::ptrdiff_t>(0, (it - times_.begin()) - 1));
  return std::pow(ratio_, steps_[k]);
}

void velocity_blur(const cv::Mat& sharp, const cv::Mat& depth, const CameraRays& rays, const Eigen::Vector3d& omega_c,
                   const Eigen::Vector3d& v_c, double fx, double fy, double exposure_s, int max_samples, cv::Mat& out) {
  out.create(sharp.size(), CV_32F);
  const Eigen::Vector3f w = omega_c.cast<float>(), v = v_c.cast<float>();
  const auto T = static_cast<float>(exposure_s);
  const int W = sharp.cols, H = sharp.rows;
  auto bilinear = [&](float x, float y) {
    x = std::clamp(x, 0.0f, static_cast<float>(W - 1));
    y = std::clamp(y, 0.0f, static_cast<float>(H - 1));
    const int x0 = std::min(static_cast<int>(x), W - 2), y0 = std::min(static_cast<int>(y), H - 2);
    const float ax = x - static_cast<float>(x0), ay = y - static_cast<float>(y0);
    const float* r0 = sharp.ptr<float>(y0);
    const float* r1 = sharp.ptr<float>(y0 + 1);
    const float top = r0[x0] + ax * (r0[x0 + 1] - r0[x0]);
    const float bottom = r1[x0] + ax * (r1[x0 + 1] - r1[x0]);
    return top + ay * (bottom - top);
  };
  for (int r = 0; r < H; ++r) {
    const float* in = sharp.ptr<float>(r);
    const float* z = depth.ptr<float>(r);
    float* o = out.ptr<float>(r);
    for (int c = 0; c < W; ++c) {
      const Eigen::Vector3f P = z[c] * rays.ray[static_cast<size_t>(r) * static_cast<size_t>(W) + static_cast<size_t>(c)];
      if (!(z[c] > 0) || P.z() < 0.05f) {
        o[c] = in[c];
        continue;
      }
      // A static point seen from a moving camera: dP/dt = -omega x P - v.
      const Eigen::Vector3f dP = -w.cross(P) - v;
      const float iz2 = 1.0f / (P.z() * P.z());
      const float du = static_cast<float>(fx) * (dP.x() * P.z() - P.x() * dP.z()) * iz2 * T;
      const float dv = static_cast<float>(fy) * (dP.y() * P.z() - P.y() * dP.z()) * iz2 * T;
      const float len = std::sqrt(du * du + dv * dv);
      const int n = std::clamp(static_cast<int>(std::ceil(len)) + 1, 1, max_samples);
      if (n <= 2 && len < 0.5f) {
        o[c] = in[c];
        continue;
      }
      float sum = 0;
      for (int k = 0; k < n; ++k) {
        const float s = (static_cast<float>(k) + 0.5f) / static_cast<float>(n) - 0.5f;
        sum += bilinear(static_cast<float>(c) + s * du, static_cast<float>(r) + s * dv);
      }
      o[c] = sum / static_cast<float>(n);
    }
  }
}

std::vector<float> vignetting_gain(int width, int height, double cx, double cy, double strength) {
  std::vector<float> g(static_cast<size_t>(width) * static_cast<size_t>(height));
  const double corner2 = std::max({cx * cx + cy * cy, (width - cx) * (width - cx) + cy * cy,
                                   cx * cx + (height - cy) * (height - cy),
                                   (width - cx) * (width - cx) + (height - cy) * (height - cy)});
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c) {
      const double d2 = (c - cx) * (c - cx) + (r - cy) * (r - cy);
      g[static_cast<size_t>(r) * static_cast<size_t>(width) + static_cast<size_t>(c)] =
          static_cast<float>(1.0 - strength * d2 / corner2);
    }
  return g;
}

}  // namespace crvios::sim
