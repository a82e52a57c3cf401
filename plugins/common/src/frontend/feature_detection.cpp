#include "feature_detection.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>

namespace crvios::common {

int GridShape::cell_of(const cv::Point2f& p) const {
  const int c = std::clamp(static_cast<int>(std::floor(p.x * cols / static_cast<double>(width))), 0, cols - 1);
  const int r = std::clamp(static_cast<int>(std::floor(p.y * rows / static_cast<double>(height))), 0, rows - 1);
  return r * cols + c;
}

cv::Rect GridShape::cell_rect(int r, int c) const {
  // ceil(k * W / n): the first integer pixel whose floor(x * n / W) is k.
  auto edge = [](int k, int size, int n) { return (k * size + n - 1) / n; };
  const int x0 = edge(c, width, cols), x1 = edge(c + 1, width, cols);
  const int y0 = edge(r, height, rows), y1 = edge(r + 1, height, rows);
  return {x0, y0, x1 - x0, y1 - y0};
}

namespace {

// FAST needs 3 pixels of context around a candidate.
constexpr int kFastRadius = 3;
// Highest per-cell FAST threshold the adaptation reaches.
constexpr int kMaxAdaptiveThreshold = 120;

struct Candidate {
  cv::Point2f p;
  float response;
  int load;  // features the cell would hold before this one
};

void block(cv::Mat& mask, const cv::Point2f& p, int r) {
  const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
  const cv::Rect box = cv::Rect(x - r, y - r, 2 * r + 1, 2 * r + 1) & cv::Rect(0, 0, mask.cols, mask.rows);
  if (box.area() > 0) mask(box).setTo(0);
}

bool free_at(const cv::Mat& mask, const cv::Point2f& p) {
  const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
  return x >= 0 && y >= 0 && x < mask.cols && y < mask.rows && mask.at<uint8_t>(y, x) != 0;
}

}  // namespace

std::vector<cv::Point2f> detect_in_grid(const cv::Mat& img, const GridShape& grid,
                                        const std::vector<cv::Point2f>& existing, const DetectionParams& params) {
  const int cells = grid.rows * grid.cols;
  const int cap = (params.max_features + cells - 1) / cells;
  const int budget = params.max_features - static_cast<int>(existing.size());
  if (budget <= 0) return {};

  const bool adaptive = params.cell_thresholds != nullptr;
  if (adaptive && params.cell_thresholds->size() != static_cast<size_t>(cells))
    params.cell_thresholds->assign(static_cast<size_t>(cells), params.fast_threshold);
  std::vector<int> count(static_cast<size_t>(cells), 0);
  cv::Mat mask(img.rows, img.cols, CV_8U, cv::Scalar(255));
  for (const cv::Point2f& p : existing) {
    ++count[static_cast<size_t>(grid.cell_of(p))];
    block(mask, p, params.min_distance);
  }

  const cv::Rect image(0, 0, img.cols, img.rows);
  std::vector<Candidate> cand;
  std::vector<cv::KeyPoint> kps;
  std::vector<cv::KeyPoint> usable;
  for (int r = 0; r < grid.rows; ++r) {
    for (int c = 0; c < grid.cols; ++c) {
      const int cell = r * grid.cols + c;
      const int need = cap - count[static_cast<size_t>(cell)];
      if (need <= 0) continue;
      const cv::Rect inner = grid.cell_rect(r, c);
      const cv::Rect roi =
          cv::Rect(inner.x - kFastRadius, inner.y - kFastRadius, inner.width + 2 * kFastRadius,
                   inner.height + 2 * kFastRadius) &
          image;
      auto detect = [&](int threshold) {
        kps.clear();
        cv::FAST(img(roi), kps, threshold, true);
        usable.clear();
        for (cv::KeyPoint& k : kps) {
          k.pt.x += static_cast<float>(roi.x);
          k.pt.y += static_cast<float>(roi.y);
          if (inner.contains(cv::Point(static_cast<int>(k.pt.x), static_cast<int>(k.pt.y))) && free_at(mask, k.pt))
            usable.push_back(k);
        }
      };
      const int threshold = adaptive ? (*params.cell_thresholds)[static_cast<size_t>(cell)] : params.fast_threshold;
      detect(threshold);
      if (adaptive) {
        // Aim at a few times what the cell needs (room for the distance
        // test); steps of 25 % up, back down as soon as it runs short.
        int& t = (*params.cell_thresholds)[static_cast<size_t>(cell)];
        const int found = static_cast<int>(usable.size());
        if (found > 8 * need + 16)
          t = std::min(kMaxAdaptiveThreshold, t + std::max(1, t / 4));
        else if (found < 2 * need + 2)
          t = std::max(params.fast_threshold, t - std::max(1, t / 4));
        if (found < need && threshold > params.fast_threshold) detect(params.fast_threshold);
      }
      if (count[static_cast<size_t>(cell)] + static_cast<int>(usable.size()) < params.min_per_cell &&
          params.fast_threshold > 1)
        detect(std::max(1, params.fast_threshold / 2));
      std::sort(usable.begin(), usable.end(),
                [](const cv::KeyPoint& a, const cv::KeyPoint& b) { return a.response > b.response; });
      int taken = 0;
      for (const cv::KeyPoint& k : usable) {
        if (taken >= need) break;
        if (!free_at(mask, k.pt)) continue;  // blocked by a stronger new corner
        cand.push_back({k.pt, k.response, count[static_cast<size_t>(cell)] + taken});
        block(mask, k.pt, params.min_distance);
        ++taken;
      }
    }
  }
  if (static_cast<int>(cand.size()) > budget) {
    std::stable_sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) {
      if (a.load != b.load) return a.load < b.load;
      return a.response > b.response;
    });
    cand.resize(static_cast<size_t>(budget));
  }
  std::vector<cv::Point2f> out;
  out.reserve(cand.size());
  for (const Candidate& k : cand) out.push_back(k.p);
  return out;
}

}  // namespace crvios::common
