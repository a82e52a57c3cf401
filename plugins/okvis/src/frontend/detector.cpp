#include "crvios/okvis/keypoints.hpp"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

namespace crvios::okvis {

struct Detector::Impl {
  cv::Ptr<cv::BRISK> brisk = cv::BRISK::create();
  // Buffers kept from frame to frame: fresh image-sized allocations cost
  // page faults that were most of the detector's time.
  cv::Mat dx, dy, taken;
  std::vector<float> xx, yy, xy, response;

  /// Harris response det(M) - k tr(M)^2 of the 3x3-summed gradient products
  /// of 3x3 Sobel derivatives, in OpenCV's cornerHarris units (derivatives
  /// scaled by 1 / (4 * 3 * 255)); 0 on the one-pixel border.
  void harris(const cv::Mat& image);
};

void Detector::Impl::harris(const cv::Mat& image) {
  cv::Sobel(image, dx, CV_16S, 1, 0, 3);
  cv::Sobel(image, dy, CV_16S, 0, 1, 3);
  const int W = image.cols, H = image.rows;
  const size_t n = static_cast<size_t>(W) * static_cast<size_t>(H);
  xx.resize(n);
  yy.resize(n);
  xy.resize(n);
  response.assign(n, 0.0f);
  // Products summed horizontally over three pixels.
  for (int y = 0; y < H; ++y) {
    const int16_t* gx = dx.ptr<int16_t>(y);
    const int16_t* gy = dy.ptr<int16_t>(y);
    float* a = xx.data() + static_cast<size_t>(y) * W;
    float* b = yy.data() + static_cast<size_t>(y) * W;
    float* c = xy.data() + static_cast<size_t>(y) * W;
    for (int x = 1; x < W - 1; ++x) {
      float sa = 0.0f, sb = 0.0f, sc = 0.0f;
      for (int k = -1; k <= 1; ++k) {
        const float u = gx[x + k], v = gy[x + k];
        sa += u * u;
        sb += v * v;
        sc += u * v;
      }
      a[x] = sa;
      b[x] = sb;
      c[x] = sc;
    }
  }
  constexpr float kScale = 1.0f / (4.0f * 3.0f * 255.0f);
  constexpr float kScale4 = kScale * kScale * kScale * kScale;
  for (int y = 1; y < H - 1; ++y) {
    const size_t o = static_cast<size_t>(y) * W;
    float* r = response.data() + o;
    for (int x = 1; x < W - 1; ++x) {
      const size_t i = o + static_cast<size_t>(x);
      const float a = xx[i - W] + xx[i] + xx[i + W];
      const float b = yy[i - W] + yy[i] + yy[i + W];
      const float c = xy[i - W] + xy[i] + xy[i + W];
      r[x] = kScale4 * (a * b - c * c - 0.04f * (a + b) * (a + b));
    }
  }
}

Detector::Detector(const DetectorOptions& options) : options_(options), impl_(new Impl) {
  // OpenCV's worker threads would hide the per-core cost the paper measures
  // (the estimator runs on one pinned core); the setting is process-wide.
  cv::setNumThreads(1);
  if (options.max_features < 1 || options.grid_rows < 1 || options.grid_cols < 1 || options.min_distance < 0) {
    delete impl_;
    throw std::invalid_argument("okvis detector: max_features, grid_rows and grid_cols must be >= 1, got " +
                                std::to_string(options.max_features) + ", " + std::to_string(options.grid_rows) +
                                ", " + std::to_string(options.grid_cols));
  }
}

Detector::~Detector() { delete impl_; }

namespace {

struct Candidate {
  float response;
  int x, y;
};

/// Sub-pixel position of the response peak at the integer local maximum
/// whose response is r[0] (row stride W), as BRISK refines its single-scale
/// keypoints: the quadric f(u, v) = a + b u + c v + d u^2 + e u v + g v^2
/// fitted by least squares to the 3x3 neighbourhood (u, v in {-1, 0, 1}),
/// and its stationary point -H^-1 (b, c), H = [2d e; e 2g].
///
/// On the symmetric 3x3 grid the least-squares coefficients decouple:
/// b = sum(u r) / 6, c = sum(v r) / 6, e = sum(u v r) / 4, and
/// d = sum_{u = +-1} r / 6 - sum_{u = 0} r / 3 (g likewise in v).
/// Returns (0, 0) where the quadric has no maximum (H not negative definite:
/// an edge or a flat response) or its maximum lies more than a pixel away,
/// where the quadric no longer describes the peak; integer positions are
/// then the better estimate.
Eigen::Vector2d subpixel_offset(const float* r, int W) {
  const float m[3][3] = {{r[-W - 1], r[-W], r[-W + 1]}, {r[-1], r[0], r[1]}, {r[W - 1], r[W], r[W + 1]}};
  double su = 0.0, sv = 0.0, suv = 0.0, su_side = 0.0, su_mid = 0.0, sv_side = 0.0, sv_mid = 0.0;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      const double v = m[j][i];
      const int du = i - 1, dv = j - 1;
      su += du * v;
      sv += dv * v;
      suv += du * dv * v;
      (du != 0 ? su_side : su_mid) += v;
      (dv != 0 ? sv_side : sv_mid) += v;
    }
  }
  const double b = su / 6.0, c = sv / 6.0, e = suv / 4.0;
  const double d = su_side / 6.0 - su_mid / 3.0, g = sv_side / 6.0 - sv_mid / 3.0;
  const double h11 = 2.0 * d, h22 = 2.0 * g, det = h11 * h22 - e * e;
  if (!(h11 < 0.0) || !(det > 0.0)) return Eigen::Vector2d::Zero();
  // -H^-1 (b, c) with H^-1 = [h22 -e; -e h11] / det.
  const Eigen::Vector2d offset(-(h22 * b - e * c) / det, -(h11 * c - e * b) / det);
  if (!(offset.cwiseAbs().maxCoeff() <= 1.0)) return Eigen::Vector2d::Zero();
  return offset;
}

}  // namespace

ImageFeatures Detector::detect(const cv::Mat& image) const {
  const DetectorOptions& o = options_;
  impl_->harris(image);
  const std::vector<float>& response = impl_->response;
  std::vector<Candidate> candidates;
  const float threshold = static_cast<float>(o.harris_threshold);
  const int W = image.cols;
  const int border = std::max(o.border, 2);
  for (int y = border; y < image.rows - border; ++y) {
    const float* r = response.data() + static_cast<size_t>(y) * W;
    for (int x = border; x < W - border; ++x) {
      const float v = r[x];
      if (!(v > threshold)) continue;
      // A local maximum of its 3x3 neighbourhood.
      if (v < r[x - 1] || v < r[x + 1] || v < r[x - W - 1] || v < r[x - W] || v < r[x - W + 1] || v < r[x + W - 1] ||
          v < r[x + W] || v < r[x + W + 1])
        continue;
      candidates.push_back({v, x, y});
    }
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.response > b.response; });

  // Two passes over the strongest first: an even share per grid cell, then
  // the rest of the budget to whatever is strongest, always min_distance
  // (square neighbourhood) from everything taken.
  const int cells = o.grid_rows * o.grid_cols;
  const int share = (o.max_features + cells - 1) / cells;
  std::vector<int> per_cell(static_cast<size_t>(cells), 0);
  cv::Mat& taken = impl_->taken;
  taken.create(image.size(), CV_8U);
  taken.setTo(0);
  std::vector<char> used(candidates.size(), 0);
  std::vector<cv::KeyPoint> kps;
  auto take = [&](size_t k) {
    const Candidate& c = candidates[k];
    const cv::Rect box(c.x - o.min_distance, c.y - o.min_distance, 2 * o.min_distance + 1, 2 * o.min_distance + 1);
    taken(box & cv::Rect(0, 0, image.cols, image.rows)).setTo(1);
    used[k] = 1;
    const Eigen::Vector2d offset =
        o.subpixel ? subpixel_offset(response.data() + static_cast<size_t>(c.y) * W + c.x, W) : Eigen::Vector2d::Zero();
    kps.emplace_back(static_cast<float>(c.x + offset.x()), static_cast<float>(c.y + offset.y()),
                     static_cast<float>(kReferenceSize), -1.0f, c.response);
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t k = 0; k < candidates.size() && static_cast<int>(kps.size()) < o.max_features; ++k) {
      const Candidate& c = candidates[k];
      if (used[k] || taken.at<uint8_t>(c.y, c.x)) continue;
      const int cell = (c.y * o.grid_rows / image.rows) * o.grid_cols + c.x * o.grid_cols / image.cols;
      if (pass == 0) {
        if (per_cell[static_cast<size_t>(cell)] >= share) continue;
        ++per_cell[static_cast<size_t>(cell)];
      }
      take(k);
    }
  }

  ImageFeatures out;
  if (kps.empty()) {
    out.descriptors = cv::Mat(0, kDescriptorBytes, CV_8U);
    return out;
  }
  impl_->brisk->compute(image, kps, out.descriptors);  // drops keypoints it cannot describe
  out.keypoints.reserve(kps.size());
  for (const cv::KeyPoint& kp : kps)
    out.keypoints.push_back({Eigen::Vector2d(kp.pt.x, kp.pt.y), static_cast<double>(kp.size), kp.response});
  out.landmark.assign(out.keypoints.size(), 0);
  return out;
}

int hamming(const uint8_t* a, const uint8_t* b) {
  int d = 0;
  for (int k = 0; k < kDescriptorBytes; k += 8) {
    uint64_t x, y;
    std::memcpy(&x, a + k, 8);
    std::memcpy(&y, b + k, 8);
    d += __builtin_popcountll(x ^ y);
  }
  return d;
}

}  // namespace crvios::okvis
