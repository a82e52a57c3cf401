// `crvios sim-compare`: the realism report of a simulated sequence against a
// real one over the same timestamps (image statistics of cam0, stereo match
// rate when both have cam1, IMU residual band powers).
#pragma once

#include "crvios/host/realism/image_stats.hpp"
#include "crvios/host/realism/imu_bands.hpp"

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace crvios::realism {

/// Statistics of one clip, each a mean over its frames.
struct ClipStats {
  size_t frames = 0;
  double fast_corners = 0, grid_coverage = 0;
  double mean = 0, std_dev = 0, noise = 0, sharpness = 0, gradient = 0;
  std::vector<double> klt_survival;        ///< after 1, 5, 10 frames
  std::optional<double> stereo_match;      ///< mean over stereo pairs
  /// Share of all FAST corners (pooled over frames) in each row band, top first.
  std::vector<double> fast_band_share;
  /// Stereo, pooled over pairs, per row band: share of the left corners, and
  /// the fraction of those matched.
  std::vector<double> stereo_band_share, stereo_band_match;
  std::optional<ImuBandPowers> imu;
};

/// Frames of a EuRoC folder at the given times (all of them when empty).
/// A frame is taken when some time in `only_ns` lies within tolerance_ns.
struct Clip {
  std::string root;
  std::vector<int64_t> t_ns;
  std::vector<cv::Mat> cam0, cam1;  ///< cam1 empty for a mono folder
  std::vector<dataset::ImuSample> imu;
  Calibration calibration;
  std::optional<std::string> groundtruth;  ///< its ground-truth file, if it has one
};
Clip load_clip(const std::string& root, const std::vector<int64_t>& only_ns = {}, int64_t tolerance_ns = 1'000'000);

/// Paired frame timestamps of a EuRoC folder (no image decoded).
std::vector<int64_t> clip_times(const std::string& root);

/// Image statistics; the IMU bands too when the clip has ground truth.
ClipStats measure_clip(const Clip& clip, const StatOptions& o);

struct CompareOptions {
  std::string real_dir, sim_dir, out_dir;
  std::string real_groundtruth;  ///< empty: the real folder's own (state_groundtruth_estimate0 or groundtruth.tum)
  int64_t match_tolerance_ns = 1'000'000;
  StatOptions stats;
};

struct CompareResult {
  ClipStats real, sim;
  size_t common_frames = 0;
};

/// Measures both clips on their common timestamps; writes the side-by-side
/// PNG (and report.json) to out_dir when given. Throws InputError.
CompareResult compare(const CompareOptions& options);

/// The table: one row per statistic, real, sim, sim/real.
void print_table(std::ostream& os, const CompareResult& r);

}  // namespace crvios::realism
