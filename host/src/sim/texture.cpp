#include "crvios/host/sim/texture.hpp"

#include "crvios/host/sim/rng.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace crvios::sim {

MipTexture::MipTexture(cv::Mat level0) : base_(std::move(level0)) { rebuild(); }

void MipTexture::rebuild() {
  levels_.assign(1, base_);
  while (levels_.back().cols > 2 && levels_.back().rows > 2) {
    const cv::Mat& prev = levels_.back();
    cv::Mat next;
    cv::resize(prev, next, cv::Size((prev.cols + 1) / 2, (prev.rows + 1) / 2), 0, 0, cv::INTER_AREA);
    levels_.push_back(next);
  }
}

float MipTexture::bilinear(size_t level, float u, float v) const {
  const cv::Mat& m = levels_[level];
  const float scale = 1.0f / static_cast<float>(1u << level);
  const float x = u * scale - 0.5f, y = v * scale - 0.5f;
  const float fx0 = std::floor(x), fy0 = std::floor(y);
  const float ax = x - fx0, ay = y - fy0;
  const int x0 = std::clamp(static_cast<int>(fx0), 0, m.cols - 1), x1 = std::min(x0 + 1, m.cols - 1);
  const int y0 = std::clamp(static_cast<int>(fy0), 0, m.rows - 1), y1 = std::min(y0 + 1, m.rows - 1);
  const uint8_t* r0 = m.ptr<uint8_t>(y0);
  const uint8_t* r1 = m.ptr<uint8_t>(y1);
  const float top = static_cast<float>(r0[x0]) + ax * (static_cast<float>(r0[x1]) - static_cast<float>(r0[x0]));
  const float bottom = static_cast<float>(r1[x0]) + ax * (static_cast<float>(r1[x1]) - static_cast<float>(r1[x0]));
  return (top + ay * (bottom - top)) * (1.0f / 255.0f);
}

float MipTexture::sample(float u, float v, float lod) const {
  if (lod <= 0.0f) return bilinear(0, u, v);
  const float max_lod = static_cast<float>(levels_.size() - 1);
  if (lod >= max_lod) return bilinear(levels_.size() - 1, u, v);
  const auto l0 = static_cast<size_t>(lod);
  const float f = lod - static_cast<float>(l0);
  const float a = bilinear(l0, u, v);
  if (f < 1e-3f) return a;
  return a + f * (bilinear(l0 + 1, u, v) - a);
}

namespace {

void fill_rect(cv::Mat& img, double x0, double y0, double w, double h, float value) {
  const int c0 = std::max(0, static_cast<int>(std::lround(x0))), c1 = std::min(img.cols, static_cast<int>(std::lround(x0 + w)));
  const int r0 = std::max(0, static_cast<int>(std::lround(y0))), r1 = std::min(img.rows, static_cast<int>(std::lround(y0 + h)));
  for (int r = r0; r < r1; ++r) {
    float* row = img.ptr<float>(r);
    std::fill(row + c0, row + std::max(c0, c1), value);
  }
}

void fill_checker(cv::Mat& img, double x0, double y0, double w, double h, double cell, float a, float b) {
  const int c0 = std::max(0, static_cast<int>(x0)), c1 = std::min(img.cols, static_cast<int>(x0 + w));
  const int r0 = std::max(0, static_cast<int>(y0)), r1 = std::min(img.rows, static_cast<int>(y0 + h));
  for (int r = r0; r < r1; ++r) {
    float* row = img.ptr<float>(r);
    const auto ry = static_cast<long>(std::floor((r - y0) / cell));
    for (int c = c0; c < c1; ++c) {
      const auto cx = static_cast<long>(std::floor((c - x0) / cell));
      row[c] = ((cx + ry) & 1) ? a : b;
    }
  }
}

void disc_coverage(cv::Mat& img, double cu, double cv, double radius, float value, bool is_float) {
  const int c0 = std::max(0, static_cast<int>(std::floor(cu - radius - 1)));
  const int c1 = std::min(img.cols - 1, static_cast<int>(std::ceil(cu + radius + 1)));
  const int r0 = std::max(0, static_cast<int>(std::floor(cv - radius - 1)));
  const int r1 = std::min(img.rows - 1, static_cast<int>(std::ceil(cv + radius + 1)));
  const double r2 = radius * radius;
  for (int r = r0; r <= r1; ++r)
    for (int c = c0; c <= c1; ++c) {
      int inside = 0;
      for (int sy = 0; sy < 4; ++sy)
        for (int sx = 0; sx < 4; ++sx) {
          const double x = c + (sx + 0.5) / 4.0 - cu, y = r + (sy + 0.5) / 4.0 - cv;
          inside += (x * x + y * y <= r2) ? 1 : 0;
        }
      if (!inside) continue;
      const float cover = static_cast<float>(inside) / 16.0f;
      if (is_float) {
        float& p = img.at<float>(r, c);
        p = p + cover * (value - p);
      } else {
        uint8_t& p = img.at<uint8_t>(r, c);
        const float old = static_cast<float>(p) / 255.0f;
        p = cv::saturate_cast<uint8_t>(std::lround(255.0f * (old + cover * (value - old))));
      }
    }
}

}  // namespace

void paint_disc(cv::Mat& texture, double cu, double cv, double radius_texels, float albedo) {
  disc_coverage(texture, cu, cv, radius_texels, albedo, texture.type() == CV_32F);
}

cv::Mat paint_room_texture(int width, int height, double texel_m, uint64_t seed) {
  Rng rng(seed);
  cv::Mat img(height, width, CV_32F, cv::Scalar(0.5));
  const double w_m = width * texel_m, h_m = height * texel_m, area = w_m * h_m;

  // Smooth shading at three scales (value noise upsampled bicubically).
  const double cells[3] = {1.2, 0.4, 0.12};
  const double amps[3] = {0.16, 0.10, 0.07};
  for (int o = 0; o < 3; ++o) {
    const int gw = static_cast<int>(std::ceil(w_m / cells[o])) + 2, gh = static_cast<int>(std::ceil(h_m / cells[o])) + 2;
    cv::Mat grid(gh, gw, CV_32F);
    for (int r = 0; r < gh; ++r)
      for (int c = 0; c < gw; ++c) grid.at<float>(r, c) = static_cast<float>(amps[o] * rng.uniform(-1.0, 1.0));
    cv::Mat up;
    cv::resize(grid, up, img.size(), 0, 0, cv::INTER_CUBIC);
    img += up;
  }

  // Random rectangles, an octave of sizes at a time (small to large would
  // bury the small ones; large first keeps every scale visible).
  const double base_scale = 0.015;
  for (int o = 5; o >= 0; --o) {
    const double s = base_scale * std::pow(2.0, o);
    const auto count = static_cast<long>(0.13 * area / (s * s));
    for (long k = 0; k < count; ++k) {
      const double rw = s * rng.uniform(0.4, 1.6) / texel_m, rh = s * rng.uniform(0.4, 1.6) / texel_m;
      const double x = rng.uniform(-rw, width), y = rng.uniform(-rh, height);
      fill_rect(img, x, y, rw, rh, static_cast<float>(rng.uniform(0.05, 0.95)));
    }
    // Discs of the same octave, fewer.
    const auto discs = static_cast<long>(0.03 * area / (s * s));
    for (long k = 0; k < discs; ++k) {
      const double radius = 0.5 * s * rng.uniform(0.5, 1.5) / texel_m;
      // One draw per statement, in the order GCC evaluated the arguments
      // (last first): a seed gives the same texture under any compiler.
      const auto albedo = static_cast<float>(rng.uniform(0.05, 0.95));
      const double y = rng.uniform(0, height), x = rng.uniform(0, width);
      disc_coverage(img, x, y, radius, albedo, true);
    }
  }
  // Checkerboard patches (calibration-target-like), one per ~2 m^2.
  const auto patches = std::max<long>(1, static_cast<long>(area / 2.0));
  for (long k = 0; k < patches; ++k) {
    const double pw = rng.uniform(0.15, 0.6) / texel_m, ph = rng.uniform(0.15, 0.6) / texel_m;
    const double cell = rng.uniform(0.015, 0.06) / texel_m;
    const float a = static_cast<float>(rng.uniform(0.05, 0.35)), b = static_cast<float>(rng.uniform(0.65, 0.95));
    const double y = rng.uniform(-ph, height), x = rng.uniform(-pw, width);  // as above
    fill_checker(img, x, y, pw, ph, cell, a, b);
  }
  cv::Mat out;
  img.convertTo(out, CV_8U, 255.0);
  return out;
}

}  // namespace crvios::sim
