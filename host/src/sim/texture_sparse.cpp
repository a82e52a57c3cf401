// The realistic room texture: mostly plain surfaces (painted walls, foam
// mattresses, carpet) with a fine low-contrast grain, and texture only in
// patches (posters, mats, boxes) and on tape strips, as in the EuRoC Vicon
// rooms, where whole image regions carry no corner.
#include "crvios/host/sim/rng.hpp"
#include "crvios/host/sim/texture.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace crvios::sim {

namespace {

/// Value noise of `cell_m` cells and amplitude amp, added to img.
void add_value_noise(cv::Mat& img, double texel_m, double cell_m, double amp, Rng& rng) {
  const double w_m = img.cols * texel_m, h_m = img.rows * texel_m;
  const int gw = static_cast<int>(std::ceil(w_m / cell_m)) + 2, gh = static_cast<int>(std::ceil(h_m / cell_m)) + 2;
  cv::Mat grid(gh, gw, CV_32F);
  for (int r = 0; r < gh; ++r)
    for (int c = 0; c < gw; ++c) grid.at<float>(r, c) = static_cast<float>(amp * rng.uniform(-1.0, 1.0));
  cv::Mat up;
  cv::resize(grid, up, img.size(), 0, 0, cv::INTER_LINEAR);
  img += up;
}

void skip_value_noise_draws(const cv::Mat& img, double texel_m, double cell_m, Rng& rng) {
  const auto gw = static_cast<long>(std::ceil(img.cols * texel_m / cell_m)) + 2;
  const auto gh = static_cast<long>(std::ceil(img.rows * texel_m / cell_m)) + 2;
  for (long k = 0; k < gw * gh; ++k) (void)rng.uniform(-1.0, 1.0);
}

/// Multiplies img by 1 + the multi-octave grain (SparseTextureOptions).
void add_grain(cv::Mat& img, double texel_m, const SparseTextureOptions& o, uint64_t seed) {
  if (!(o.grain_amplitude > 0) || o.grain_octaves <= 0) return;
  Rng rng(stream_id(seed, 0x6EA1u));
  cv::Mat grain(img.size(), CV_32F, cv::Scalar(0));
  // Uniform knots of half-width sqrt(3) * amplitude have std = amplitude.
  const double half_width = std::sqrt(3.0) * o.grain_amplitude;
  for (int k = 0; k < o.grain_octaves; ++k)
    add_value_noise(grain, texel_m, std::max(texel_m, o.grain_finest_m * std::pow(2.0, k)), half_width, rng);
  grain += 1.0;
  img = img.mul(grain);
}

void fill(cv::Mat& img, const cv::Rect& r, float value) {
  const cv::Rect clipped = r & cv::Rect(0, 0, img.cols, img.rows);
  if (clipped.area() > 0) img(clipped).setTo(value);
}

}  // namespace

cv::Mat paint_sparse_room_texture(int width, int height, double texel_m, uint64_t seed,
                                  const SparseTextureOptions& o) {
  Rng rng(seed);
  const double area = width * texel_m * height * texel_m;
  const float base = static_cast<float>(rng.uniform(o.plain_albedo_min, o.plain_albedo_max));
  cv::Mat img(height, width, CV_32F, cv::Scalar(base));
  add_value_noise(img, texel_m, 1.5, o.shading_amplitude, rng);
  add_value_noise(img, texel_m, 0.35, 0.5 * o.shading_amplitude, rng);
  // The draws the former single-octave grain took here keep the layout
  // below (panels, patches, strips) of a seed where it was; the grain has
  // its own stream.
  skip_value_noise_draws(img, texel_m, 2.5 * texel_m, rng);

  // Plain panels of another albedo (mattresses, boards, posters' backs):
  // long edges, corners only at their four ends.
  const auto panels = static_cast<long>(std::floor(o.panels_per_m2 * area + rng.uniform()));
  for (long k = 0; k < panels; ++k) {
    const int w = static_cast<int>(rng.uniform(0.3, 1.6) / texel_m), h = static_cast<int>(rng.uniform(0.3, 1.6) / texel_m);
    // One draw per statement, in the order GCC evaluated the arguments (last
    // first): a seed gives the same texture under any compiler.
    const auto albedo = static_cast<float>(rng.uniform(o.plain_albedo_min, o.plain_albedo_max));
    const int y = static_cast<int>(rng.uniform(-0.5 * h, height)), x = static_cast<int>(rng.uniform(-0.5 * w, width));
    fill(img, cv::Rect(x, y, w, h), albedo);
  }

  // Textured patches until their area reaches the fraction (overlaps make
  // the covered area a little smaller).
  double covered = 0;
  for (int guard = 0; covered < o.textured_fraction * area && guard < 1000; ++guard) {
    const double pw = rng.uniform(o.patch_min_m, o.patch_max_m), ph = rng.uniform(o.patch_min_m, o.patch_max_m);
    const int w = std::max(8, static_cast<int>(pw / texel_m)), h = std::max(8, static_cast<int>(ph / texel_m));
    const int x = static_cast<int>(rng.uniform(-0.5 * w, width - 0.5 * w));
    const int y = static_cast<int>(rng.uniform(-0.5 * h, height - 0.5 * h));
    const cv::Rect r = cv::Rect(x, y, w, h) & cv::Rect(0, 0, width, height);
    if (r.area() <= 0) continue;
    cv::Mat patch8 = paint_room_texture(r.width, r.height, texel_m, rng.next());
    cv::Mat patch;
    patch8.convertTo(patch, CV_32F, o.patch_contrast / 255.0, 0.5 * (1.0 - o.patch_contrast) + rng.uniform(-0.1, 0.1));
    patch.copyTo(img(r));
    covered += r.area() * texel_m * texel_m;
  }

  // Tape strips: dark, with light specks (the markers on the EuRoC floor).
  const auto strips = static_cast<long>(std::floor(o.strips_per_m2 * area + rng.uniform()));
  for (long k = 0; k < strips; ++k) {
    const bool along_u = rng.uniform() < 0.5;
    const double len = rng.uniform(0.6, 2.0) / texel_m, wid = o.strip_width_m / texel_m;
    const int sw = static_cast<int>(along_u ? len : wid), sh = static_cast<int>(along_u ? wid : len);
    const int x = static_cast<int>(rng.uniform(0, width)), y = static_cast<int>(rng.uniform(0, height));
    fill(img, cv::Rect(x, y, sw, sh), static_cast<float>(rng.uniform(0.05, 0.15)));
    const auto specks = static_cast<long>(len * texel_m / o.speck_spacing_m);
    for (long s = 0; s < specks; ++s) {
      const double a = rng.uniform(0.0, 1.0) * len, b = rng.uniform(0.15, 0.7) * wid;
      const int spw = static_cast<int>(rng.uniform(o.speck_length_min_m, o.speck_length_max_m) / texel_m);
      const int sph = static_cast<int>(rng.uniform(o.speck_width_min_m, o.speck_width_max_m) / texel_m);
      const cv::Rect speck = along_u ? cv::Rect(x + static_cast<int>(a), y + static_cast<int>(b), spw, sph)
                                     : cv::Rect(x + static_cast<int>(b), y + static_cast<int>(a), sph, spw);
      fill(img, speck & cv::Rect(x, y, sw, sh), static_cast<float>(rng.uniform(0.75, 0.95)));
    }
  }
  add_grain(img, texel_m, o, seed);
  cv::Mat out;
  img.convertTo(out, CV_8U, 255.0);
  return out;
}

}  // namespace crvios::sim
