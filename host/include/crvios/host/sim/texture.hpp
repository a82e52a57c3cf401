// Mipmapped grey textures of the simulated room, and the procedural pattern
// painted on them.
//
// Anti-aliasing is by trilinear mipmap lookup: the renderer passes the
// footprint of a pixel on the surface (in level-0 texels) and the lookup
// blends the two pyramid levels around it, so distant or oblique surfaces
// neither alias nor shimmer from frame to frame (KLT depends on that).
#pragma once

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <cstring>
#include <vector>

namespace crvios::sim {

class MipTexture {
 public:
  MipTexture() = default;
  /// level0: CV_8UC1; its size should be a multiple of 64 so that the first
  /// six levels halve exactly.
  explicit MipTexture(cv::Mat level0);

  /// Rebuilds the pyramid after base() changed.
  void rebuild();
  /// The 8-bit source of level 0 (paint on it, then rebuild()).
  cv::Mat& base() { return base_; }
  /// Level k (CV_8UC1; level 0 is base()). 8-bit rather than float: a float
  /// pyramid measured no faster (the lookup is bound by cache misses) at 4x
  /// the memory.
  const cv::Mat& level(size_t k) const { return levels_[k]; }
  size_t levels() const { return levels_.size(); }

  /// Albedo in [0, 1] at level-0 texel coordinates (u, v) (texel (i, j)
  /// covers [i, i+1) x [j, j+1)) at level of detail lod = log2(footprint in
  /// level-0 texels); lod <= 0 is plain bilinear on level 0.
  float sample(float u, float v, float lod) const;

 private:
  float bilinear(size_t level, float u, float v) const;
  cv::Mat base_;
  std::vector<cv::Mat> levels_;
};

/// Paints the procedural room texture (w x h texels of texel_m metres):
/// smooth multi-octave shading, random rectangles from ~1.5 cm to ~60 cm,
/// checkerboard patches and discs, so that corners exist at every scale a
/// camera 1-6 m away resolves. Deterministic in seed. Returns CV_8UC1.
/// log2 to ~0.01 (enough for a level of detail) without a libm call.
inline float fast_log2(float x) {
  uint32_t bits = 0;
  std::memcpy(&bits, &x, sizeof bits);
  const float e = static_cast<float>(static_cast<int>((bits >> 23) & 255u) - 127);
  bits = (bits & 0x007FFFFFu) | 0x3F800000u;  // mantissa in [1, 2)
  float m = 0;
  std::memcpy(&m, &bits, sizeof m);
  return e + (-0.34484843f * m + 2.02466578f) * m - 1.67982697f;
}

cv::Mat paint_room_texture(int width, int height, double texel_m, uint64_t seed);

/// The realistic texture (texture_sparse.cpp): plain, slightly shaded
/// surfaces with a fine grain, plain panels, textured patches over textured_fraction of
/// the area and dark tape strips with light specks.
struct SparseTextureOptions {
  double plain_albedo_min = 0.2, plain_albedo_max = 0.95;
  double shading_amplitude = 0.08;  ///< of the smooth large-scale variation
  double grain_amplitude = 0.01;    ///< of the fine grain (fabric, paint)
  double panels_per_m2 = 0.6;       ///< plain rectangles of another albedo
  double textured_fraction = 0.12;
  double patch_min_m = 0.3, patch_max_m = 1.3;
  double patch_contrast = 0.55;     ///< dense texture's contrast inside a patch
  double strips_per_m2 = 0.08;
  double strip_width_m = 0.06;
};
cv::Mat paint_sparse_room_texture(int width, int height, double texel_m, uint64_t seed,
                                  const SparseTextureOptions& options = {});

/// Adds an anti-aliased disc (exact area coverage per texel by 4x4
/// supersampling) centred at level-0 texel coordinates (cu, cv).
void paint_disc(cv::Mat& texture, double cu, double cv, double radius_texels, float albedo);

}  // namespace crvios::sim
