// The stereo tracker on synthetic images with known motion: accuracy of
// temporal and stereo tracking, RANSAC against planted outliers, gyro
// prediction, feature budget, grid, ids and track lengths, image scale,
// mono mode and input checks.
#include <doctest/doctest.h>

#include <crvios/common/frontend/stereo_tracker.hpp>
#include <crvios/core/stats/percentile.hpp>

#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>

#include "synthetic_images.hpp"

using namespace crvios::common;
using crvios::core::CameraModel;
using crvios::core::percentile;
using crvios::test::make_texture;
using crvios::test::shifted_view;
using crvios::test::synthetic_pinhole;

namespace {

const cv::Size kSize(752, 480);
const Eigen::Vector2d kOrigin(200.0, 150.0);
constexpr double kBaseline = 0.11;
constexpr double kDisparity = 12.5;  // a fronto-parallel plane at f * b / d = 3.96 m

Eigen::Isometry3d stereo_extrinsics() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(-kBaseline, 0, 0);  // cam1 to the right of cam0
  return T;
}

struct Sequence {
  cv::Mat texture = make_texture(1300, 900, 11);
  Eigen::Vector2d step{2.3, -1.1};
  cv::Mat left(int k) const { return shifted_view(texture, kSize, kOrigin, k * step); }
  // Content of the right image sits kDisparity pixels further left.
  cv::Mat right(int k) const {
    return shifted_view(texture, kSize, kOrigin, k * step - Eigen::Vector2d(kDisparity, 0));
  }
};

struct Errors {
  std::vector<double> temporal, stereo, epipolar_px;
};

// Runs a translating stereo sequence and checks the per-frame invariants;
// returns the errors against the truth.
Errors run_translation(StereoTracker& tracker, const Sequence& seq, int frames) {
  Errors e;
  std::map<uint64_t, FeatureObservation> prev;
  uint64_t max_id_seen = 0;
  bool any = false;
  for (int k = 0; k < frames; ++k) {
    const cv::Mat l = seq.left(k);
    const cv::Mat r = tracker.is_stereo() ? seq.right(k) : cv::Mat();
    const auto& feats = tracker.process(k * 50000000LL, l, r, Eigen::Matrix3d::Identity());
    const TrackerStats& st = tracker.stats();
    CHECK(static_cast<int>(feats.size()) <= tracker.max_features());
    CHECK(st.features == static_cast<int>(feats.size()));
    CHECK(st.features == st.tracked + st.detected);
    std::set<uint64_t> ids;
    std::map<uint64_t, FeatureObservation> cur;
    int stereo = 0;
    for (const FeatureObservation& f : feats) {
      CHECK(ids.insert(f.id).second);
      cur[f.id] = f;
      stereo += f.stereo ? 1 : 0;
      auto it = prev.find(f.id);
      if (it != prev.end()) {
        CHECK(f.track_length == it->second.track_length + 1);
        e.temporal.push_back((f.uv0 - (it->second.uv0 + seq.step)).norm());
      } else {
        CHECK(f.track_length == 1);
        if (any) CHECK(f.id > max_id_seen);  // ids are never reused
      }
      if (f.stereo) {
        e.stereo.push_back((f.uv1 - (f.uv0 - Eigen::Vector2d(kDisparity, 0))).norm());
        e.epipolar_px.push_back(std::abs(f.n1.y() - f.n0.y()) * 450.0);
      }
    }
    for (const FeatureObservation& f : feats) max_id_seen = std::max(max_id_seen, f.id);
    any = any || !feats.empty();
    CHECK(st.stereo_matched == stereo);
    if (k == 0) CHECK(st.tracked == 0);
    prev = cur;
  }
  return e;
}

// Features per cell of the grid over the original image.
std::vector<int> cell_counts(const std::vector<FeatureObservation>& feats, int rows, int cols) {
  std::vector<int> n(static_cast<size_t>(rows * cols), 0);
  for (const FeatureObservation& f : feats) {
    const int c = std::clamp(static_cast<int>(f.uv0.x() * cols / kSize.width), 0, cols - 1);
    const int r = std::clamp(static_cast<int>(f.uv0.y() * rows / kSize.height), 0, rows - 1);
    ++n[static_cast<size_t>(r * cols + c)];
  }
  return n;
}

}  // namespace

TEST_CASE("stereo tracker follows a known translation to sub-pixel accuracy") {
  const Sequence seq;
  TrackerParams p;
  StereoTracker tracker(synthetic_pinhole(), synthetic_pinhole(), stereo_extrinsics(), p);
  const Errors e = run_translation(tracker, seq, 12);
  const double t50 = percentile(e.temporal, 0.5), t95 = percentile(e.temporal, 0.95);
  const double s50 = percentile(e.stereo, 0.5), s95 = percentile(e.stereo, 0.95);
  MESSAGE("temporal error median ", t50, " px, p95 ", t95, " (", e.temporal.size(), " tracks); stereo median ", s50,
          " px, p95 ", s95, "; features in the last frame ", tracker.features().size());
  REQUIRE(e.temporal.size() > 1000);
  CHECK(t50 < 0.1);
  CHECK(t95 < 0.3);
  CHECK(s50 < 0.1);
  CHECK(s95 < 0.3);
  CHECK(percentile(e.epipolar_px, 1.0) < p.stereo_epipolar_threshold_px);
  // Nothing disturbs this scene: the features live through the sequence.
  int long_lived = 0;
  for (const FeatureObservation& f : tracker.features()) long_lived += f.track_length >= 10 ? 1 : 0;
  CHECK(long_lived >= 0.7 * static_cast<double>(tracker.features().size()));
  CHECK(tracker.features().size() >= 150);
  const std::vector<int> cells = cell_counts(tracker.features(), p.grid_rows, p.grid_cols);
  CHECK(*std::max_element(cells.begin(), cells.end()) <= 10);  // ceil(200 / 20)
}

TEST_CASE("two-point RANSAC rejects features on a patch that moves against the scene") {
  const cv::Mat bg = make_texture(1300, 900, 21);
  const cv::Mat fg = make_texture(1300, 900, 22);
  const Eigen::Vector2d step_bg(6.0, -2.0), step_fg(6.0, 8.0);
  const cv::Rect patch0(300, 160, 160, 160);
  auto patch_at = [&](int k) {
    return cv::Rect2d(patch0.x + k * step_fg.x(), patch0.y + k * step_fg.y(), patch0.width, patch0.height);
  };
  auto render = [&](int k, double dx) {
    cv::Mat img = shifted_view(bg, kSize, kOrigin, k * step_bg - Eigen::Vector2d(dx, 0));
    const cv::Mat top = shifted_view(fg, kSize, kOrigin, k * step_fg - Eigen::Vector2d(dx, 0));
    const cv::Rect2d pr = patch_at(k);
    const cv::Rect r(static_cast<int>(std::lround(pr.x - dx)), static_cast<int>(std::lround(pr.y)), pr.width,
                     pr.height);
    top(r).copyTo(img(r));
    return img;
  };
  auto inside = [](const cv::Rect2d& r, const Eigen::Vector2d& uv, double margin) {
    return uv.x() > r.x + margin && uv.x() < r.x + r.width - margin && uv.y() > r.y + margin &&
           uv.y() < r.y + r.height - margin;
  };

  StereoTracker tracker(synthetic_pinhole(), synthetic_pinhole(), stereo_extrinsics(), TrackerParams{});
  std::map<uint64_t, FeatureObservation> prev;
  std::vector<double> bg_err;
  int in_patch_before = 0, in_patch_survived = 0, rejected = 0, bg_before = 0, bg_survived = 0;
  for (int k = 0; k < 6; ++k) {
    const auto& feats = tracker.process(k, render(k, 0.0), render(k, kDisparity), Eigen::Matrix3d::Identity());
    if (k > 0) rejected += tracker.stats().ransac_rejected;
    std::set<uint64_t> now;
    for (const FeatureObservation& f : feats) {
      now.insert(f.id);
      auto it = prev.find(f.id);
      if (it == prev.end()) continue;
      const cv::Rect2d before = patch_at(k - 1);
      if (inside(before, it->second.uv0, 8.0)) ++in_patch_survived;
      if (!inside(before, it->second.uv0, -12.0)) bg_err.push_back((f.uv0 - (it->second.uv0 + step_bg)).norm());
    }
    if (k > 0)
      for (const auto& [id, f] : prev) {
        if (inside(patch_at(k - 1), f.uv0, 8.0)) ++in_patch_before;
        // Background features away from the patch and the image border.
        if (!inside(patch_at(k - 1), f.uv0, -12.0) && f.uv0.x() > 20 && f.uv0.x() < kSize.width - 20 &&
            f.uv0.y() > 20 && f.uv0.y() < kSize.height - 20) {
          ++bg_before;
          bg_survived += now.count(id) ? 1 : 0;
        }
      }
    prev.clear();
    for (const FeatureObservation& f : feats) prev[f.id] = f;
  }
  MESSAGE("patch features tracked into the next frame: ", in_patch_before, ", survived ", in_patch_survived,
          "; RANSAC rejected ", rejected, "; background kept ", bg_survived, "/", bg_before,
          ", error median ", percentile(bg_err, 0.5), " px, p95 ", percentile(bg_err, 0.95));
  REQUIRE(in_patch_before >= 20);
  CHECK(in_patch_survived == 0);
  CHECK(rejected >= in_patch_before);
  CHECK(bg_survived >= 0.95 * bg_before);
  CHECK(percentile(bg_err, 0.5) < 0.1);
  CHECK(percentile(bg_err, 0.95) < 0.3);
}

TEST_CASE("gyro prediction lets KLT follow a fast rotation (mono)") {
  const cv::Mat tex = make_texture(1700, 1100, 31);
  const CameraModel cam = synthetic_pinhole();
  Eigen::Matrix3d K_tex = cam.K();
  K_tex(0, 2) = 850.0;
  K_tex(1, 2) = 550.0;
  const Eigen::Matrix3d Kinv = cam.K().inverse();
  // Orientation of camera k in the reference camera: 6 deg/frame yaw, 1 deg/frame pitch.
  auto R_ref_k = [](int k) {
    return Eigen::Matrix3d(Eigen::AngleAxisd(k * 6.0 * M_PI / 180, Eigen::Vector3d::UnitY()) *
                           Eigen::AngleAxisd(k * 1.0 * M_PI / 180, Eigen::Vector3d::UnitX()));
  };
  auto render = [&](int k) {
    const Eigen::Matrix3d H = K_tex * R_ref_k(k) * Kinv;
    cv::Matx33d Hc;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Hc(r, c) = H(r, c);
    cv::Mat out;
    cv::warpPerspective(tex, out, Hc, kSize, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT_101);
    return out;
  };
  auto run = [&](bool predict, std::vector<double>& err, int& carried, int& offered) {
    StereoTracker tracker(cam, std::nullopt, Eigen::Isometry3d::Identity(), TrackerParams{});
    std::map<uint64_t, FeatureObservation> prev;
    carried = offered = 0;
    for (int k = 0; k < 6; ++k) {
      const Eigen::Matrix3d R = k == 0 ? Eigen::Matrix3d::Identity() : Eigen::Matrix3d(R_ref_k(k - 1).transpose() * R_ref_k(k));
      const Eigen::Matrix3d H = cam.K() * R.transpose() * Kinv;  // truth: previous pixel -> current pixel
      const auto& feats = tracker.process(k, render(k), cv::Mat(), predict ? R : Eigen::Matrix3d::Identity());
      for (const auto& [id, f] : prev) {
        const Eigen::Vector3d h = H * Eigen::Vector3d(f.uv0.x(), f.uv0.y(), 1.0);
        if (cam.in_image(h.head<2>() / h.z(), 10.0)) ++offered;
      }
      for (const FeatureObservation& f : feats) {
        CHECK_FALSE(f.stereo);
        CHECK(std::isnan(f.uv1.x()));
        auto it = prev.find(f.id);
        if (it == prev.end()) continue;
        ++carried;
        const Eigen::Vector3d h = H * Eigen::Vector3d(it->second.uv0.x(), it->second.uv0.y(), 1.0);
        err.push_back((f.uv0 - h.head<2>() / h.z()).norm());
      }
      CHECK(tracker.stats().stereo_matched == 0);
      prev.clear();
      for (const FeatureObservation& f : feats) prev[f.id] = f;
    }
  };
  std::vector<double> err_pred, err_none;
  int carried_pred = 0, offered_pred = 0, carried_none = 0, offered_none = 0;
  run(true, err_pred, carried_pred, offered_pred);
  run(false, err_none, carried_none, offered_none);
  MESSAGE("with gyro prediction: ", carried_pred, "/", offered_pred, " carried, error median ",
          percentile(err_pred, 0.5), " px, p95 ", percentile(err_pred, 0.95), "; without: ", carried_none, "/",
          offered_none, ", p95 ", percentile(err_none, 0.95), " px");
  REQUIRE(offered_pred > 500);
  CHECK(carried_pred >= 0.9 * offered_pred);
  // 6 deg between frames visibly deforms a KLT window near the image edge
  // (translation-only patch model): about 0.05 px median at 2 deg/frame,
  // 0.14 px at 6 deg/frame.
  CHECK(percentile(err_pred, 0.5) < 0.2);
  CHECK(percentile(err_pred, 0.95) < 0.5);
  // The prediction is what makes this work: ~47 px per frame is beyond
  // what the 3-level pyramid recovers by itself.
  CHECK(carried_pred > carried_none + 0.3 * offered_pred);
}

TEST_CASE("exposure changes between frames and between the cameras") {
  const Sequence seq;
  // Every other frame 30 % darker; the right camera 15 % darker than the left.
  auto gain = [](int k) { return k % 2 == 0 ? 1.0 : 0.7; };
  auto run = [&](bool normalize, std::vector<double>& err, std::vector<double>& stereo_err, int& carried,
                 int& offered) {
    TrackerParams p;
    p.normalize_brightness = normalize;
    StereoTracker tracker(synthetic_pinhole(), synthetic_pinhole(), stereo_extrinsics(), p);
    std::map<uint64_t, FeatureObservation> prev;
    carried = offered = 0;
    for (int k = 0; k < 10; ++k) {
      cv::Mat l, r;
      seq.left(k).convertTo(l, CV_8U, gain(k));
      seq.right(k).convertTo(r, CV_8U, 0.85 * gain(k));
      const auto& feats = tracker.process(k, l, r, Eigen::Matrix3d::Identity());
      offered += static_cast<int>(prev.size());
      for (const FeatureObservation& f : feats) {
        if (f.stereo) stereo_err.push_back((f.uv1 - (f.uv0 - Eigen::Vector2d(kDisparity, 0))).norm());
        auto it = prev.find(f.id);
        if (it == prev.end()) continue;
        ++carried;
        err.push_back((f.uv0 - (it->second.uv0 + seq.step)).norm());
      }
      prev.clear();
      for (const FeatureObservation& f : feats) prev[f.id] = f;
    }
  };
  std::vector<double> err_on, err_off, st_on, st_off;
  int carried_on = 0, offered_on = 0, carried_off = 0, offered_off = 0;
  run(true, err_on, st_on, carried_on, offered_on);
  run(false, err_off, st_off, carried_off, offered_off);
  MESSAGE("alternating 30 % exposure: normalized: ", carried_on, "/", offered_on, " carried, error median ",
          percentile(err_on, 0.5), " p95 ", percentile(err_on, 0.95), " px, stereo p95 ", percentile(st_on, 0.95),
          "; not normalized: ", carried_off, "/", offered_off, ", error median ", percentile(err_off, 0.5), " p95 ",
          percentile(err_off, 0.95), " px");
  REQUIRE(offered_on > 1000);
  CHECK(carried_on >= 0.95 * offered_on);
  CHECK(percentile(err_on, 0.5) < 0.1);
  CHECK(percentile(err_on, 0.95) < 0.3);
  CHECK(percentile(st_on, 0.5) < 0.1);
  CHECK(percentile(st_on, 0.95) < 0.3);
}

TEST_CASE("max_features changes online and the grid budget holds") {
  const Sequence seq;
  TrackerParams p;
  p.max_features = 200;
  StereoTracker tracker(synthetic_pinhole(), synthetic_pinhole(), stereo_extrinsics(), p);
  for (int k = 0; k < 4; ++k) tracker.process(k, seq.left(k), seq.right(k), Eigen::Matrix3d::Identity());
  CHECK(tracker.features().size() > 150);
  tracker.set_max_features(45);
  CHECK(tracker.max_features() == 45);
  tracker.process(4, seq.left(4), seq.right(4), Eigen::Matrix3d::Identity());
  CHECK(tracker.features().size() <= 45);
  CHECK(tracker.features().size() >= 40);
  CHECK(tracker.stats().detected == 0);  // pruned to the budget, nothing new
  std::vector<int> cells = cell_counts(tracker.features(), p.grid_rows, p.grid_cols);
  CHECK(*std::max_element(cells.begin(), cells.end()) <= 3);  // ceil(45 / 20)
  // The survivors are the long-lived ones.
  for (const FeatureObservation& f : tracker.features()) CHECK(f.track_length >= 4);
  tracker.set_max_features(120);
  tracker.process(5, seq.left(5), seq.right(5), Eigen::Matrix3d::Identity());
  CHECK(tracker.features().size() <= 120);
  CHECK(tracker.features().size() >= 100);
  cells = cell_counts(tracker.features(), p.grid_rows, p.grid_cols);
  CHECK(*std::max_element(cells.begin(), cells.end()) <= 6);
}

TEST_CASE("image_scale: features reported in original pixels") {
  const Sequence seq;
  TrackerParams p;
  p.image_scale = 0.5;
  const CameraModel cam = synthetic_pinhole();
  StereoTracker tracker(cam, cam, stereo_extrinsics(), p);
  const Errors e = run_translation(tracker, seq, 8);
  MESSAGE("scale 0.5: temporal error median ", percentile(e.temporal, 0.5), " px, p95 ",
          percentile(e.temporal, 0.95), " (original pixels); features ", tracker.features().size());
  REQUIRE(e.temporal.size() > 300);
  CHECK(percentile(e.temporal, 0.5) < 0.2);
  CHECK(percentile(e.temporal, 0.95) < 0.6);
  CHECK(percentile(e.stereo, 0.5) < 0.2);
  for (const FeatureObservation& f : tracker.features()) {
    CHECK((cam.pixel_to_normalized(f.uv0) - f.n0).norm() < 1e-6);
    if (f.stereo) CHECK((cam.pixel_to_normalized(f.uv1) - f.n1).norm() < 1e-6);
  }
}

TEST_CASE("mono mode on a translation and reset") {
  const Sequence seq;
  StereoTracker tracker(synthetic_pinhole(), std::nullopt, Eigen::Isometry3d::Identity(), TrackerParams{});
  CHECK_FALSE(tracker.is_stereo());
  const Errors e = run_translation(tracker, seq, 6);
  CHECK(e.stereo.empty());
  CHECK(percentile(e.temporal, 0.95) < 0.3);
  uint64_t max_id = 0;
  for (const FeatureObservation& f : tracker.features()) max_id = std::max(max_id, f.id);
  tracker.reset();
  CHECK(tracker.features().empty());
  const auto& feats = tracker.process(7, seq.left(7), cv::Mat(), Eigen::Matrix3d::Identity());
  REQUIRE_FALSE(feats.empty());
  for (const FeatureObservation& f : feats) {
    CHECK(f.track_length == 1);
    CHECK(f.id > max_id);
  }
}

TEST_CASE("bad input is refused with an exception, not a crash") {
  const CameraModel cam = synthetic_pinhole();
  TrackerParams p;
  StereoTracker stereo(cam, cam, stereo_extrinsics(), p);
  const cv::Mat good(480, 752, CV_8U, cv::Scalar(0));
  CHECK_THROWS_WITH_AS(stereo.process(0, cv::Mat(480, 700, CV_8U), good, Eigen::Matrix3d::Identity()),
                       doctest::Contains("700x480"), std::invalid_argument);
  CHECK_THROWS_AS(stereo.process(0, cv::Mat(480, 752, CV_8UC3), good, Eigen::Matrix3d::Identity()),
                  std::invalid_argument);
  CHECK_THROWS_WITH_AS(stereo.process(0, good, cv::Mat(), Eigen::Matrix3d::Identity()),
                       doctest::Contains("right image is empty"), std::invalid_argument);
  Eigen::Matrix3d nan = Eigen::Matrix3d::Identity();
  nan(0, 1) = std::nan("");
  CHECK_THROWS_AS(stereo.process(0, good, good, nan), std::invalid_argument);
  // A blank frame is valid input with nothing to track.
  CHECK(stereo.process(0, good, good, Eigen::Matrix3d::Identity()).empty());

  auto make = [&](TrackerParams q) { StereoTracker t(cam, cam, stereo_extrinsics(), q); };
  TrackerParams q = p;
  q.klt_window = 14;
  CHECK_THROWS_AS(make(q), std::invalid_argument);
  q = p;
  q.image_scale = 0.0;
  CHECK_THROWS_AS(make(q), std::invalid_argument);
  q = p;
  q.grid_rows = 0;
  CHECK_THROWS_AS(make(q), std::invalid_argument);
  q = p;
  q.max_features = 0;
  CHECK_THROWS_AS(make(q), std::invalid_argument);
  CHECK_THROWS_AS(StereoTracker(cam, cam, Eigen::Isometry3d::Identity(), p), std::invalid_argument);
}
