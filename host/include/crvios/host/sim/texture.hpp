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
  /// Surface grain (fabric weave, carpet pile, paint, paper) on every
  /// surface, prints included: a multiplicative albedo modulation summed
  /// over grain_octaves octaves of value noise from grain_finest_m up, each
  /// of relative std grain_amplitude (equal contrast per octave: the 1/f
  /// amplitude spectrum of natural surfaces, so the grain looks alike from
  /// 1 m and from 5 m). The amplitude is measured: in plain regions of the
  /// real V1_01 frames (mattresses, carpet; 80 x 60 to 200 x 130 px) the
  /// 7 px high-pass std is 3.5-3.9 DN at 135-165 DN, against 1.5 DN of
  /// temporal noise alone: a grain of 2.2-2.4 % of the level; this grain
  /// renders 2.2-2.3 % in the sim's plain regions 3-5 m away.
  double grain_amplitude = 0.03;
  int grain_octaves = 6;
  double grain_finest_m = 0.004;  ///< one texel: finer than a pixel at 1 m (2.2 mm)
  double panels_per_m2 = 0.6;       ///< plain rectangles of another albedo
  double textured_fraction = 0.12;
  double patch_min_m = 0.3, patch_max_m = 1.3;
  /// Dense texture's contrast inside a patch: prints (posters, the play
  /// mat, the checkerboard) are ink on paper, black 40 DN beside white at
  /// or past saturation (255) in the real frames, so near full contrast.
  double patch_contrast = 0.85;
  /// Tape strips per m^2 of every face: the real floor under the flight
  /// area carries ~0.6 (4 strips on the ~6 m^2 of floor the first
  /// V1_01_micro frame sees), the walls next to none.
  double strips_per_m2 = 0.25;
  double strip_width_m = 0.06;
  /// Light specks on a strip: one per speck_spacing_m of its length, each
  /// a rectangle of a length and a width drawn from these ranges.
  double speck_length_min_m = 0.008, speck_length_max_m = 0.02;
  double speck_width_min_m = 0.004, speck_width_max_m = 0.01;
  double speck_spacing_m = 0.04;
};

/// The realistic texture of each kind of surface. In the real V1_01 frames
/// the floor carries most corners (78 % of the FAST corners lie in the lower
/// half of the image at rest, 61 % in motion): marker tape with dense light
/// specks and play mats on a plain carpet, while the walls are plain paint
/// and foam mattresses with a few posters. One texture on every face put the
/// sim's corners on the walls instead (16 % in the lower half at rest).
struct RoomTextureOptions {
  SparseTextureOptions walls = walls_default();  ///< walls, ceiling and every object
  SparseTextureOptions floor = floor_default();

  static SparseTextureOptions walls_default() {
    SparseTextureOptions o;
    o.panels_per_m2 = 0.3;
    o.textured_fraction = 0.03;
    o.strips_per_m2 = 0.05;
    return o;
  }
  /// Tape 10 cm wide with specks 1.5-3.5 x 0.6-1.5 cm every 3 cm, about
  /// 0.6 strips and 15 % of mats per m^2, as the real floor under the flight
  /// area.
  static SparseTextureOptions floor_default() {
    SparseTextureOptions o;
    o.panels_per_m2 = 0.3;
    o.textured_fraction = 0.15;
    o.strips_per_m2 = 0.6;
    o.strip_width_m = 0.1;
    o.speck_length_min_m = 0.015, o.speck_length_max_m = 0.035;
    o.speck_width_min_m = 0.006, o.speck_width_max_m = 0.015;
    o.speck_spacing_m = 0.03;
    return o;
  }
};
cv::Mat paint_sparse_room_texture(int width, int height, double texel_m, uint64_t seed,
                                  const SparseTextureOptions& options = {});

/// Adds an anti-aliased disc (exact area coverage per texel by 4x4
/// supersampling) centred at level-0 texel coordinates (cu, cv).
void paint_disc(cv::Mat& texture, double cu, double cv, double radius_texels, float albedo);

}  // namespace crvios::sim
