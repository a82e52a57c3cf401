#include "crvios/common/frontend/stereo_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <random>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <crvios/core/time/cpu_clock.hpp>
#include "crvios/common/frontend/two_point_ransac.hpp"
#include "brightness_matching.hpp"
#include "feature_detection.hpp"

namespace crvios::common {

using core::CameraModel;
using core::thread_cpu_ns;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Pyramid levels above the base for left-right KLT of a feature seeded with
// last frame's disparity.
constexpr int kSeededLevels = 1;

struct Track {
  uint64_t id;
  cv::Point2f p0, p1;      // processed-image pixels, left / right
  Eigen::Vector2d n0, n1;  // normalized undistorted
  bool stereo;
  int length;
};

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument("stereo tracker: " + what); }

void check_params(const TrackerParams& p) {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) bad(what);
  };
  need(p.max_features >= 1, "max_features " + std::to_string(p.max_features) + " (expected >= 1)");
  need(p.grid_rows >= 1 && p.grid_cols >= 1, "grid " + std::to_string(p.grid_rows) + "x" +
                                                  std::to_string(p.grid_cols) + " (expected >= 1 each)");
  need(p.min_per_cell >= 0, "min_per_cell must be >= 0");
  need(p.fast_threshold >= 1 && p.fast_threshold <= 255, "fast_threshold must be in [1, 255]");
  need(p.klt_window >= 3 && p.klt_window % 2 == 1, "klt_window " + std::to_string(p.klt_window) +
                                                        " (expected odd and >= 3)");
  need(p.pyramid_levels >= 0 && p.pyramid_levels <= 8, "pyramid_levels must be in [0, 8]");
  need(p.klt_max_iterations >= 1, "klt_max_iterations must be >= 1");
  need(std::isfinite(p.klt_epsilon) && p.klt_epsilon > 0, "klt_epsilon must be > 0");
  need(std::isfinite(p.stereo_epipolar_threshold_px) && p.stereo_epipolar_threshold_px > 0,
       "stereo_epipolar_threshold_px must be > 0");
  need(std::isfinite(p.stereo_min_zncc) && p.stereo_min_zncc <= 1.0, "stereo_min_zncc must be <= 1");
  need(std::isfinite(p.ransac_threshold_px) && p.ransac_threshold_px > 0, "ransac_threshold_px must be > 0");
  need(p.ransac_confidence > 0 && p.ransac_confidence < 1, "ransac_confidence must be in (0, 1)");
  need(p.ransac_max_iterations >= 1, "ransac_max_iterations must be >= 1");
  need(std::isfinite(p.image_scale) && p.image_scale > 0 && p.image_scale <= 1.0,
       "image_scale must be in (0, 1]");
  need(p.min_feature_distance >= 0, "min_feature_distance must be >= 0");
}

void check_image(const cv::Mat& img, const CameraModel& cam, const char* name) {
  if (img.empty()) bad(std::string(name) + " is empty");
  if (img.type() != CV_8UC1) bad(std::string(name) + " is not 8-bit single channel (CV_8UC1)");
  if (img.cols != cam.width() || img.rows != cam.height()) {
    std::ostringstream s;
    s << name << " is " << img.cols << "x" << img.rows << ", the camera is " << cam.width() << "x" << cam.height();
    bad(s.str());
  }
}

Eigen::Vector2d to_eigen(const cv::Point2f& p) { return {p.x, p.y}; }
cv::Point2f to_cv(const Eigen::Vector2d& p) { return {static_cast<float>(p.x()), static_cast<float>(p.y())}; }

}  // namespace

struct StereoTracker::Impl {
  TrackerParams params;
  int pending_max_features;
  CameraModel cam0_full;
  std::optional<CameraModel> cam1_full;
  CameraModel cam0;  // at the processing scale
  std::optional<CameraModel> cam1;
  Eigen::Matrix3d R_c1_c0;
  Eigen::Matrix3d E_c1_c0;  // n1^T E n0 = 0 for a true stereo match
  double stereo_threshold_n;
  double ransac_threshold_n0, ransac_threshold_n1;

  std::vector<Track> tracks;
  std::vector<cv::Mat> pyr0, pyr1, prev_pyr0;
  cv::Mat scaled0, scaled1, matched1, normalized0;
  cv::Mat patch_a, patch_b;  // zncc work
  std::vector<int> cell_thresholds;  // adaptive FAST thresholds, per grid cell
  cv::Mat left;  // the processed left image of this frame (may alias the caller's)
  double brightness_target = 0.0;  // left-image mean held by normalize_brightness
  BrightnessWork gain_work;
  bool have_prev = false;
  uint64_t next_id = 0;
  std::mt19937 rng{20180101u};
  std::vector<FeatureObservation> out;
  TrackerStats stats;

  Impl(CameraModel c0, std::optional<CameraModel> c1, const Eigen::Isometry3d& T_c1_c0, TrackerParams p)
      : params(p), pending_max_features(p.max_features), cam0_full(std::move(c0)), cam1_full(std::move(c1)),
        cam0(cam0_full.scaled(p.image_scale)) {
    if (cam1_full) cam1 = cam1_full->scaled(p.image_scale);
    R_c1_c0 = T_c1_c0.linear();
    const Eigen::Vector3d t = T_c1_c0.translation();
    if (!R_c1_c0.allFinite() || !t.allFinite()) bad("T_c1_c0 is not finite");
    if ((R_c1_c0 * R_c1_c0.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6)
      bad("T_c1_c0 rotation is not orthonormal");
    if (cam1 && t.norm() < 1e-9) bad("T_c1_c0 has no baseline: stereo needs distinct camera centres");
    Eigen::Matrix3d tx;
    tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
    E_c1_c0 = tx * R_c1_c0;
    const double f1 = cam1 ? cam1->focal() : cam0.focal();
    stereo_threshold_n = params.stereo_epipolar_threshold_px * 2.0 / (cam0.focal() + f1);
    ransac_threshold_n0 = params.ransac_threshold_px / cam0.focal();
    ransac_threshold_n1 = params.ransac_threshold_px / f1;
    if (params.opencv_threads > 0) cv::setNumThreads(params.opencv_threads);
  }

  cv::Size win() const { return {params.klt_window, params.klt_window}; }
  cv::TermCriteria criteria() const {
    return {cv::TermCriteria::COUNT | cv::TermCriteria::EPS, params.klt_max_iterations, params.klt_epsilon};
  }

  void klt(const std::vector<cv::Mat>& from, const std::vector<cv::Mat>& to, const std::vector<cv::Point2f>& p,
           std::vector<cv::Point2f>& q, std::vector<uint8_t>& ok, int levels = -1) {
    ok.assign(p.size(), 0);
    if (p.empty()) return;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(from, to, p, q, ok, err, win(), levels < 0 ? params.pyramid_levels : levels,
                             criteria(), cv::OPTFLOW_USE_INITIAL_FLOW);
  }

  // Where a left point at infinity appears in the right image.
  cv::Point2f rotation_guess(const Eigen::Vector2d& n0, const cv::Point2f& fallback) const {
    const Eigen::Vector2d g = cam1->project(R_c1_c0 * Eigen::Vector3d(n0.x(), n0.y(), 1.0));
    return cam1->in_image(g) ? to_cv(g) : fallback;
  }

  // Left -> right matching of points of the current left image. q1 holds an
  // initial guess where has_guess is set (e.g. last frame's disparity); the
  // rest are seeded with the extrinsic rotation (a point at infinity).
  void stereo_match(const std::vector<cv::Point2f>& p0, const std::vector<Eigen::Vector2d>& n0,
                    std::vector<cv::Point2f>& q1, const std::vector<uint8_t>& has_guess,
                    std::vector<Eigen::Vector2d>& n1, std::vector<uint8_t>& ok, bool fresh) {
    const size_t n = p0.size();
    q1.resize(n);
    for (size_t i = 0; i < n; ++i) {
      if (i < has_guess.size() && has_guess[i]) continue;
      q1[i] = rotation_guess(n0[i], p0[i]);
    }
    // A feature matched in the last frame comes with its disparity carried
    // along, a seed within a pixel or two: it needs no coarse levels, which
    // saves most of the cost of matching it.
    std::vector<size_t> seeded, cold;
    for (size_t i = 0; i < n; ++i) (i < has_guess.size() && has_guess[i] ? seeded : cold).push_back(i);
    ok.assign(n, 0);
    for (const auto* group : {&seeded, &cold}) {
      if (group->empty()) continue;
      std::vector<cv::Point2f> a(group->size()), b(group->size());
      for (size_t j = 0; j < group->size(); ++j) {
        a[j] = p0[(*group)[j]];
        b[j] = q1[(*group)[j]];
      }
      std::vector<uint8_t> st;
      klt(pyr0, pyr1, a, b, st, group == &seeded ? std::min(params.pyramid_levels, kSeededLevels) : -1);
      for (size_t j = 0; j < group->size(); ++j) {
        q1[(*group)[j]] = b[j];
        ok[(*group)[j]] = st[j];
      }
    }
    n1.assign(n, Eigen::Vector2d(kNaN, kNaN));
    for (size_t i = 0; i < n; ++i) {
      if (!ok[i]) continue;
      const Eigen::Vector2d uv1 = to_eigen(q1[i]);
      if (!cam1->in_image(uv1)) {
        ok[i] = 0;
        continue;
      }
      n1[i] = cam1->pixel_to_normalized(uv1);
      const Eigen::Vector3d l = E_c1_c0 * Eigen::Vector3d(n0[i].x(), n0[i].y(), 1.0);
      const double d = std::abs(l.dot(Eigen::Vector3d(n1[i].x(), n1[i].y(), 1.0))) / std::hypot(l.x(), l.y());
      if (!(d < stereo_threshold_n)) ok[i] = 0;
    }
    // A corner the right camera does not see (EuRoC: hidden behind the
    // drone's own frame at the bottom of cam1) still lets a cold KLT converge
    // on some other structure along the epipolar line. Such a match then fails
    // in the next frame, and the corner is found again and again in a cell
    // that stays short of features: most tracks lived one frame. The
    // appearance check rejects it at birth. Features matched in the last
    // frame are not checked: their seed is their own verified disparity and
    // the right two-point RANSAC checks them.
    if (params.stereo_min_zncc > -1.0)
      for (size_t i = 0; i < n; ++i)
        if (ok[i] && !(i < has_guess.size() && has_guess[i] && !fresh))
          if (!(zncc(pyr0[0], p0[i], pyr1[0], q1[i]) >= params.stereo_min_zncc)) ok[i] = 0;
  }

  // Zero-mean normalized cross-correlation of the KLT windows around a in
  // img_a and b in img_b (bilinear sub-pixel sampling); -1 when a patch is flat.
  double zncc(const cv::Mat& img_a, const cv::Point2f& a, const cv::Mat& img_b, const cv::Point2f& b) {
    cv::getRectSubPix(img_a, win(), a, patch_a, CV_32F);
    cv::getRectSubPix(img_b, win(), b, patch_b, CV_32F);
    const cv::Scalar ma = cv::mean(patch_a), mb = cv::mean(patch_b);
    patch_a -= ma;
    patch_b -= mb;
    const double den = std::sqrt(patch_a.dot(patch_a) * patch_b.dot(patch_b));
    return den > 1e-9 ? patch_a.dot(patch_b) / den : -1.0;
  }

  void build_pyramids(const cv::Mat& img0, const cv::Mat& img1) {
    const cv::Mat* src0 = &img0;
    const cv::Mat* src1 = &img1;
    if (params.image_scale != 1.0) {
      cv::resize(img0, scaled0, cv::Size(cam0.width(), cam0.height()), 0, 0, cv::INTER_AREA);
      src0 = &scaled0;
      if (cam1) {
        cv::resize(img1, scaled1, cv::Size(cam1->width(), cam1->height()), 0, 0, cv::INTER_AREA);
        src1 = &scaled1;
      }
    }
    if (params.normalize_brightness) {
      // Hold the left image's mean at that of the first frame: an exposure
      // change between frames then no longer breaks KLT's brightness
      // constancy (the previous pyramid was built at the same mean).
      const double mean = cv::mean(*src0)[0];
      if (brightness_target <= 0.0) brightness_target = std::max(mean, 1.0);
      const double gain = std::clamp(brightness_target / std::max(mean, 1.0), 0.4, 2.5);
      if (std::abs(gain - 1.0) > 1e-3) {
        src0->convertTo(normalized0, CV_8U, gain);
        src0 = &normalized0;
      }
    }
    if (cam1 && params.stereo_brightness_matching) {
      match_brightness(*src0, *src1, matched1, gain_work);
      src1 = &matched1;
    }
    left = *src0;  // FAST runs on what KLT sees
    // Derivatives only for images that are the "from" side of a KLT (the
    // left image, now for stereo and next frame for temporal tracking); no
    // reuse of the caller's buffer, which is only borrowed.
    cv::buildOpticalFlowPyramid(*src0, pyr0, win(), params.pyramid_levels, true, cv::BORDER_REFLECT_101,
                                cv::BORDER_CONSTANT, false);
    if (cam1)
      cv::buildOpticalFlowPyramid(*src1, pyr1, win(), params.pyramid_levels, false, cv::BORDER_REFLECT_101,
                                  cv::BORDER_CONSTANT, false);
  }

  int track_temporal(const Eigen::Matrix3d& R_c0prev_c0cur) {
    const int64_t t_start = thread_cpu_ns();
    const size_t n = tracks.size();
    std::vector<cv::Point2f> p_prev(n), p_cur(n);
    const Eigen::Matrix3d R_cur_prev = R_c0prev_c0cur.transpose();
    for (size_t i = 0; i < n; ++i) {
      p_prev[i] = tracks[i].p0;
      // Gyro prediction: the infinite homography K R^T K^-1 applied on
      // undistorted points, re-distorted by project().
      const Eigen::Vector3d f = R_cur_prev * Eigen::Vector3d(tracks[i].n0.x(), tracks[i].n0.y(), 1.0);
      const Eigen::Vector2d g = cam0.project(f);
      p_cur[i] = cam0.in_image(g) ? to_cv(g) : p_prev[i];
    }
    std::vector<uint8_t> ok;
    klt(prev_pyr0, pyr0, p_prev, p_cur, ok);

    std::vector<size_t> alive;
    std::vector<Eigen::Vector2d> n0_cur;
    alive.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      if (!ok[i] || !cam0.in_image(to_eigen(p_cur[i]))) continue;
      const Eigen::Vector2d nn = cam0.pixel_to_normalized(to_eigen(p_cur[i]));
      if (!nn.allFinite()) continue;
      alive.push_back(i);
      n0_cur.push_back(nn);
    }

    const int64_t t_tracked = thread_cpu_ns();
    stats.tracking_ns += t_tracked - t_start;

    // Stereo: every feature is matched afresh in this frame.
    std::vector<cv::Point2f> q1;
    std::vector<Eigen::Vector2d> n1_cur;
    std::vector<uint8_t> stereo_ok(alive.size(), 0);
    if (cam1) {
      std::vector<cv::Point2f> p0(alive.size());
      std::vector<uint8_t> has_guess(alive.size(), 0);
      q1.resize(alive.size());
      for (size_t k = 0; k < alive.size(); ++k) {
        const Track& t = tracks[alive[k]];
        p0[k] = p_cur[alive[k]];
        if (t.stereo) {
          // Last frame's disparity carried along: better than the rotation-
          // only guess for near points.
          q1[k] = t.p1 + (p0[k] - t.p0);
          has_guess[k] = cam1->in_image(to_eigen(q1[k])) ? 1 : 0;
        }
      }
      std::vector<Eigen::Vector2d> n0_alive = n0_cur;
      stereo_match(p0, n0_alive, q1, has_guess, n1_cur, stereo_ok, false);
    }
    const int64_t t_matched = thread_cpu_ns();
    stats.stereo_ns += t_matched - t_tracked;

    // Two-point RANSAC on the left temporal matches and, where a feature is
    // stereo now and before, on the right ones.
    std::vector<uint8_t> keep(alive.size(), 1);
    if (cam1 && params.require_stereo)
      for (size_t k = 0; k < alive.size(); ++k) keep[k] = stereo_ok[k];
    int rejected = 0;
    {
      std::vector<Eigen::Vector2d> a, b;
      std::vector<size_t> idx;
      for (size_t k = 0; k < alive.size(); ++k)
        if (keep[k]) {
          a.push_back(tracks[alive[k]].n0);
          b.push_back(n0_cur[k]);
          idx.push_back(k);
        }
      TwoPointRansacOptions o{ransac_threshold_n0, params.ransac_confidence, params.ransac_max_iterations};
      const TwoPointRansacResult r = two_point_ransac(a, b, R_c0prev_c0cur, o, rng);
      for (size_t j = 0; j < idx.size(); ++j)
        if (!r.inlier[j]) {
          keep[idx[j]] = 0;
          ++rejected;
        }
    }
    if (cam1) {
      const Eigen::Matrix3d R1 = R_c1_c0 * R_c0prev_c0cur * R_c1_c0.transpose();
      std::vector<Eigen::Vector2d> a, b;
      std::vector<size_t> idx;
      for (size_t k = 0; k < alive.size(); ++k)
        if (keep[k] && stereo_ok[k] && tracks[alive[k]].stereo) {
          a.push_back(tracks[alive[k]].n1);
          b.push_back(n1_cur[k]);
          idx.push_back(k);
        }
      TwoPointRansacOptions o{ransac_threshold_n1, params.ransac_confidence, params.ransac_max_iterations};
      const TwoPointRansacResult r = two_point_ransac(a, b, R1, o, rng);
      for (size_t j = 0; j < idx.size(); ++j)
        if (!r.inlier[j]) {
          keep[idx[j]] = 0;
          ++rejected;
        }
    }

    std::vector<Track> next;
    next.reserve(alive.size());
    for (size_t k = 0; k < alive.size(); ++k) {
      if (!keep[k]) continue;
      Track t = tracks[alive[k]];
      t.p0 = p_cur[alive[k]];
      t.n0 = n0_cur[k];
      // A mono feature is not matched again (its stereo history is broken).
      t.stereo = cam1 && stereo_ok[k] && (t.stereo || params.require_stereo);
      if (t.stereo) {
        t.p1 = q1[k];
        t.n1 = n1_cur[k];
      } else {
        t.p1 = cv::Point2f(NAN, NAN);
        t.n1 = Eigen::Vector2d(kNaN, kNaN);
      }
      ++t.length;
      next.push_back(t);
    }
    tracks.swap(next);
    stats.ransac_ns += thread_cpu_ns() - t_matched;
    return rejected;
  }

  // Longest-lived first within each cell, then over the whole image, so that
  // no cell exceeds its share and the total stays within max_features.
  void prune() {
    const GridShape g{cam0.width(), cam0.height(), params.grid_rows, params.grid_cols};
    const int cells = g.rows * g.cols;
    const int cap = (params.max_features + cells - 1) / cells;
    std::vector<std::vector<size_t>> in_cell(static_cast<size_t>(cells));
    for (size_t i = 0; i < tracks.size(); ++i) in_cell[static_cast<size_t>(g.cell_of(tracks[i].p0))].push_back(i);
    auto longer = [&](size_t a, size_t b) {
      if (tracks[a].length != tracks[b].length) return tracks[a].length > tracks[b].length;
      return tracks[a].id < tracks[b].id;
    };
    for (auto& c : in_cell) {
      std::sort(c.begin(), c.end(), longer);
      if (static_cast<int>(c.size()) > cap) c.resize(static_cast<size_t>(cap));
    }
    size_t total = 0;
    for (const auto& c : in_cell) total += c.size();
    while (total > static_cast<size_t>(params.max_features)) {
      auto fullest = std::max_element(in_cell.begin(), in_cell.end(),
                                      [](const auto& a, const auto& b) { return a.size() < b.size(); });
      fullest->pop_back();  // its shortest-lived
      --total;
    }
    std::vector<uint8_t> keep(tracks.size(), 0);
    for (const auto& c : in_cell)
      for (size_t i : c) keep[i] = 1;
    std::vector<Track> next;
    next.reserve(total);
    for (size_t i = 0; i < tracks.size(); ++i)
      if (keep[i]) next.push_back(tracks[i]);
    tracks.swap(next);
  }

  // Seeds for matching new left corners in the right image: the rotation-
  // only guess shifted by the median offset (the disparity, mostly) that the
  // stereo features of the same cell show from their own rotation-only
  // guess, or of the whole image when the cell has too few. A seed near the
  // true disparity needs fewer KLT iterations and is less likely to lock onto
  // another period of a repetitive texture than the point-at-infinity seed.
  void disparity_prior(const GridShape& g, const std::vector<cv::Point2f>& cand,
                       const std::vector<Eigen::Vector2d>& n0, std::vector<cv::Point2f>& q1,
                       std::vector<uint8_t>& has_guess) const {
    const size_t cells = static_cast<size_t>(g.rows * g.cols);
    std::vector<std::vector<float>> ox(cells), oy(cells);
    std::vector<float> all_x, all_y;
    for (const Track& t : tracks) {
      if (!t.stereo) continue;
      const cv::Point2f o = t.p1 - rotation_guess(t.n0, t.p0);
      const size_t c = static_cast<size_t>(g.cell_of(t.p0));
      ox[c].push_back(o.x);
      oy[c].push_back(o.y);
      all_x.push_back(o.x);
      all_y.push_back(o.y);
    }
    auto median = [](std::vector<float>& v) {
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    cv::Point2f global(0.f, 0.f);
    if (all_x.size() >= 3) global = cv::Point2f(median(all_x), median(all_y));
    std::vector<cv::Point2f> per_cell(cells, global);
    for (size_t c = 0; c < cells; ++c)
      if (ox[c].size() >= 3) per_cell[c] = cv::Point2f(median(ox[c]), median(oy[c]));
    q1.resize(cand.size());
    has_guess.assign(cand.size(), 1);
    for (size_t i = 0; i < cand.size(); ++i) {
      if (!n0[i].allFinite()) {
        q1[i] = cand[i];
        continue;
      }
      q1[i] = rotation_guess(n0[i], cand[i]) + per_cell[static_cast<size_t>(g.cell_of(cand[i]))];
    }
  }

  int add_new_features() {
    const GridShape g{cam0.width(), cam0.height(), params.grid_rows, params.grid_cols};
    std::vector<cv::Point2f> existing;
    existing.reserve(tracks.size());
    for (const Track& t : tracks) existing.push_back(t.p0);
    DetectionParams dp{params.max_features, params.min_per_cell, params.fast_threshold, params.min_feature_distance,
                       params.adaptive_fast_threshold ? &cell_thresholds : nullptr};
    const std::vector<cv::Point2f> cand = detect_in_grid(left, g, existing, dp);
    if (cand.empty()) return 0;

    std::vector<Eigen::Vector2d> n0(cand.size());
    std::vector<uint8_t> valid(cand.size(), 1);
    for (size_t i = 0; i < cand.size(); ++i) {
      n0[i] = cam0.pixel_to_normalized(to_eigen(cand[i]));
      valid[i] = n0[i].allFinite() ? 1 : 0;
    }
    std::vector<cv::Point2f> q1;
    std::vector<Eigen::Vector2d> n1;
    std::vector<uint8_t> stereo_ok(cand.size(), 0);
    if (cam1) {
      const int64_t t_stereo = thread_cpu_ns();
      std::vector<uint8_t> has_guess;
      disparity_prior(g, cand, n0, q1, has_guess);
      stereo_match(cand, n0, q1, has_guess, n1, stereo_ok, true);
      stats.stereo_ns += thread_cpu_ns() - t_stereo;
    }
    int added = 0;
    for (size_t i = 0; i < cand.size(); ++i) {
      if (!valid[i]) continue;
      if (cam1 && params.require_stereo && !stereo_ok[i]) continue;
      Track t;
      t.id = next_id++;
      t.p0 = cand[i];
      t.n0 = n0[i];
      t.stereo = cam1 && stereo_ok[i];
      t.p1 = t.stereo ? q1[i] : cv::Point2f(NAN, NAN);
      t.n1 = t.stereo ? n1[i] : Eigen::Vector2d(kNaN, kNaN);
      t.length = 1;
      tracks.push_back(t);
      ++added;
    }
    return added;
  }

  Eigen::Vector2d to_original(const cv::Point2f& p, const CameraModel& scaled, const CameraModel& full) const {
    const double sx = static_cast<double>(scaled.width()) / full.width();
    const double sy = static_cast<double>(scaled.height()) / full.height();
    return {(p.x + 0.5) / sx - 0.5, (p.y + 0.5) / sy - 0.5};
  }

  void publish() {
    out.clear();
    out.reserve(tracks.size());
    int stereo = 0;
    for (const Track& t : tracks) {
      FeatureObservation o;
      o.id = t.id;
      o.uv0 = to_original(t.p0, cam0, cam0_full);
      o.n0 = t.n0;
      o.stereo = t.stereo;
      if (t.stereo) {
        o.uv1 = to_original(t.p1, *cam1, *cam1_full);
        o.n1 = t.n1;
        ++stereo;
      } else {
        o.uv1 = Eigen::Vector2d(kNaN, kNaN);
        o.n1 = Eigen::Vector2d(kNaN, kNaN);
      }
      o.track_length = t.length;
      out.push_back(o);
    }
    stats.stereo_matched = stereo;
    stats.features = static_cast<int>(out.size());
  }
};

StereoTracker::StereoTracker(CameraModel cam0, std::optional<CameraModel> cam1, Eigen::Isometry3d T_c1_c0,
                             TrackerParams params) {
  check_params(params);
  impl_ = std::make_unique<Impl>(std::move(cam0), std::move(cam1), T_c1_c0, params);
}

StereoTracker::~StereoTracker() = default;
StereoTracker::StereoTracker(StereoTracker&&) noexcept = default;
StereoTracker& StereoTracker::operator=(StereoTracker&&) noexcept = default;

void StereoTracker::set_max_features(int n) { impl_->pending_max_features = std::max(1, n); }
int StereoTracker::max_features() const { return impl_->pending_max_features; }
const TrackerParams& StereoTracker::params() const { return impl_->params; }
bool StereoTracker::is_stereo() const { return impl_->cam1.has_value(); }
const std::vector<FeatureObservation>& StereoTracker::features() const { return impl_->out; }
const TrackerStats& StereoTracker::stats() const { return impl_->stats; }

void StereoTracker::reset() {
  impl_->tracks.clear();
  impl_->out.clear();
  impl_->prev_pyr0.clear();
  impl_->have_prev = false;
  impl_->brightness_target = 0.0;
  impl_->cell_thresholds.clear();
}

const std::vector<FeatureObservation>& StereoTracker::process(int64_t /*t_ns*/, const cv::Mat& img0,
                                                              const cv::Mat& img1,
                                                              const Eigen::Matrix3d& R_c0prev_c0cur) {
  const int64_t t0 = thread_cpu_ns();
  Impl& m = *impl_;
  check_image(img0, m.cam0_full, "left image");
  if (m.cam1) check_image(img1, *m.cam1_full, "right image");
  if (!R_c0prev_c0cur.allFinite()) bad("R_c0prev_c0cur is not finite");
  // Re-orthonormalize so that a slightly drifting integrated rotation cannot
  // skew the prediction or the RANSAC model.
  const Eigen::Matrix3d R = Eigen::Quaterniond(R_c0prev_c0cur).normalized().toRotationMatrix();

  m.params.max_features = m.pending_max_features;
  m.stats = TrackerStats{};
  m.build_pyramids(img0, img1);
  const int64_t t1 = thread_cpu_ns();

  if (m.have_prev && !m.tracks.empty()) {
    m.stats.ransac_rejected = m.track_temporal(R);
  } else {
    m.tracks.clear();
  }
  const int64_t t2 = thread_cpu_ns();
  const int64_t stereo_before_detection = m.stats.stereo_ns;
  m.prune();
  m.stats.tracked = static_cast<int>(m.tracks.size());
  m.stats.detected = m.add_new_features();
  m.publish();
  const int64_t t3 = thread_cpu_ns();
  m.stats.pyramid_ns = t1 - t0;
  // Detection is what the new features cost besides their stereo matching.
  m.stats.detection_ns = (t3 - t2) - (m.stats.stereo_ns - stereo_before_detection);

  std::swap(m.prev_pyr0, m.pyr0);
  m.left.release();  // it may alias the caller's borrowed image
  m.have_prev = true;
  m.stats.cpu_ns = thread_cpu_ns() - t0;
  return m.out;
}

}  // namespace crvios::common
