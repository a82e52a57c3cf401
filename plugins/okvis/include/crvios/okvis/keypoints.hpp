// OKVIS's front-end primitives (Leutenegger et al., IJRR 2015, section 5):
// Harris corners made uniform over the image, BRISK descriptors (OpenCV's),
// Hamming matching of descriptors, stereo matching under the epipolar
// constraint. Frames: c0, c1 the two cameras; T_c1_c0 maps c0 points to c1.
#pragma once

#include <crvios/core/camera/camera_model.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace crvios::okvis {

/// BRISK descriptors are 512 bits.
inline constexpr int kDescriptorBytes = 64;
/// The keypoint size the BRISK pattern is sampled at (pixels); the
/// reprojection noise of a keypoint scales with size / kReferenceSize.
inline constexpr double kReferenceSize = 12.0;

struct Keypoint {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  double size = kReferenceSize;
  double response = 0.0;
};

/// The keypoints of one image, their descriptors (one row of
/// kDescriptorBytes CV_8U each) and the landmark each is associated with.
struct ImageFeatures {
  std::vector<Keypoint> keypoints;
  cv::Mat descriptors;
  std::vector<uint64_t> landmark;  ///< 0: none
};

struct DetectorOptions {
  int max_features = 200;   ///< per image
  int grid_rows = 4, grid_cols = 5;
  /// Harris response (OpenCV's cornerHarris on 8-bit images, k = 0.04,
  /// 3x3 blocks) a corner must exceed.
  double harris_threshold = 1e-5;
  int min_distance = 12;    ///< px between two corners (uniformity)
  int border = 24;          ///< px kept clear: the BRISK pattern's reach
  /// Refine each corner to the peak of a quadric fitted to its 3x3 Harris
  /// responses (BRISK's single-scale refinement); false: integer pixels.
  bool subpixel = true;
};

/// Harris corners, at most max_features, at least min_distance apart
/// (measured between their integer maxima), refined to sub-pixel positions,
/// spread over the grid: each cell first takes its strongest up to an even
/// share, the remaining budget then goes to the strongest corners left
/// anywhere (OKVIS's uniformity enforcement). Descriptors by BRISK.
class Detector {
 public:
  /// Throws std::invalid_argument on a non-positive budget or grid.
  explicit Detector(const DetectorOptions& options);
  ~Detector();
  Detector(const Detector&) = delete;
  Detector& operator=(const Detector&) = delete;

  ImageFeatures detect(const cv::Mat& image) const;
  void set_max_features(int n) { options_.max_features = n; }

 private:
  struct Impl;
  DetectorOptions options_;
  Impl* impl_;
};

/// Hamming distance of two descriptor rows.
int hamming(const uint8_t* a, const uint8_t* b);

struct StereoMatchOptions {
  int max_hamming = 60;
  double max_epipolar_px = 2.0;   ///< distance of the cam1 keypoint to the epipolar line
  double min_depth = 0.2, max_depth = 40.0;
};

struct StereoMatch {
  int i0, i1;
  Eigen::Vector3d p_c0;  ///< triangulated point in c0
};

/// Mutual-best Hamming matches between the keypoints of c0 and c1 that have
/// no landmark yet, within the epipolar band, triangulated (shared
/// inverse-depth triangulation) and kept when in front of both cameras
/// within the depth range.
std::vector<StereoMatch> match_stereo(const ImageFeatures& f0, const ImageFeatures& f1, const core::CameraModel& cam0,
                                      const core::CameraModel& cam1, const Eigen::Isometry3d& T_c1_c0,
                                      const StereoMatchOptions& options);

/// A landmark to look for in an image.
struct ProjectedLandmark {
  uint64_t id;
  Eigen::Vector2d uv;                 ///< predicted pixel
  std::vector<const uint8_t*> descriptors;  ///< its observations' descriptors (compared, the least distance counts)
};

struct ProjectionMatchOptions {
  double radius_px = 20.0;
  int max_hamming = 60;
};

/// For each keypoint the landmark it matches (0: none): the keypoint within
/// radius_px of a prediction with the least Hamming distance (at most
/// max_hamming); a keypoint claimed by two landmarks goes to the closer
/// descriptor. Fills f.landmark for keypoints that had none.
int match_by_projection(const std::vector<ProjectedLandmark>& landmarks, const ProjectionMatchOptions& options,
                        ImageFeatures& f);

}  // namespace crvios::okvis
