// Grid-distributed FAST detection for the tracker (private to the library).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace crvios::common {

// Cells split the image evenly; pixel x is in column floor(x * cols / width).
struct GridShape {
  int width, height, rows, cols;
  int cell_of(const cv::Point2f& p) const;
  // Integer pixels of cell (r, c): exactly those whose cell_of is (r, c).
  cv::Rect cell_rect(int r, int c) const;
};

struct DetectionParams {
  int max_features;
  int min_per_cell;
  int fast_threshold;
  int min_distance;
  /// Per-cell FAST thresholds carried from frame to frame (size rows*cols,
  /// resized and filled with fast_threshold when it does not fit), or null
  /// for fast_threshold everywhere. A cell that yields far more corners than
  /// it needs raises its threshold for the next frame, one that yields too
  /// few lowers it back toward fast_threshold: FAST's cost grows with the
  /// corners it finds (a texture-rich synthetic frame gives ~14000 at 15,
  /// the real EuRoC frames ~1100), and only the strongest few are kept.
  std::vector<int>* cell_thresholds = nullptr;
};

// New corners in the cells that hold fewer than ceil(max_features / cells)
// of `existing`, strongest (FAST score) first, at least min_distance pixels
// (square neighbourhood) from existing and from each other, at most
// max_features - existing.size() in all, emptiest cells served first.
std::vector<cv::Point2f> detect_in_grid(const cv::Mat& img, const GridShape& grid,
                                        const std::vector<cv::Point2f>& existing, const DetectionParams& params);

}  // namespace crvios::common
