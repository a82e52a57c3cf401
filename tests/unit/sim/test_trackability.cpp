// The rendered images are trackable: FAST corners tracked frame to frame by
// pyramidal KLT (OpenCV, forward-backward checked) keep hundreds of features
// per frame with long tracks, on a medium preset and on the real motion of
// V1_02_medium. A benchmark case (skipped unless asked for) measures the
// same on a whole rendered sequence read back from disk.
#include <doctest/doctest.h>

#include "crvios/host/dataset/euroc.hpp"
#include "crvios/host/sim/simulator.hpp"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <string>

using namespace crvios::sim;

namespace {

struct Track {
  cv::Point2f p;
  int length = 1;
};

/// FAST on a 6 x 8 grid, best responses first, away from live tracks.
void replenish(const cv::Mat& img, std::vector<Track>& tracks, size_t target) {
  if (tracks.size() >= target) return;
  cv::Mat mask(img.size(), CV_8U, cv::Scalar(255));
  for (const auto& t : tracks) cv::circle(mask, t.p, 10, cv::Scalar(0), -1);
  const int rows = 6, cols = 8, per_cell = static_cast<int>(target / (rows * cols)) + 1;
  std::vector<cv::KeyPoint> all;
  cv::FAST(img, all, 20, true);
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.response > b.response; });
  std::vector<int> count(static_cast<size_t>(rows * cols), 0);
  for (const auto& k : all) {
    if (tracks.size() >= target) break;
    const int x = static_cast<int>(k.pt.x), y = static_cast<int>(k.pt.y);
    if (mask.at<uint8_t>(y, x) == 0) continue;
    const auto cell = static_cast<size_t>(std::min(rows - 1, y * rows / img.rows) * cols +
                                          std::min(cols - 1, x * cols / img.cols));
    if (count[cell] >= per_cell) continue;
    ++count[cell];
    tracks.push_back({k.pt, 1});
    cv::circle(mask, k.pt, 10, cv::Scalar(0), -1);
  }
}

/// Tracks FAST + KLT features through the frames next() yields (false at the
/// end) and reports per-frame counts and track lengths.
struct TrackStats {
  std::vector<int> tracked_per_frame;  ///< features carried over from the previous frame
  std::vector<int> ended_lengths;      ///< length (frames) of every track, ended or alive at the end
  int median_tracked = 0, min_tracked = 0, median_length = 0, p90_length = 0;
  double long_share = 0;  ///< share of feature observations in tracks of >= 10 frames

  std::string str() const {
    std::ostringstream s;
    s << tracked_per_frame.size() + 1 << " frames: tracked per frame median " << median_tracked << ", min "
      << min_tracked << "; track length median " << median_length << ", p90 " << p90_length
      << " frames; share of observations in tracks >= 10 frames " << long_share;
    return s.str();
  }
};

TrackStats track(const std::function<bool(cv::Mat&)>& next) {
  TrackStats st;
  std::vector<Track> tracks;
  cv::Mat prev, img;
  const size_t target = 300;
  while (next(img)) {
    if (!prev.empty() && !tracks.empty()) {
      std::vector<cv::Point2f> p0, p1, back;
      for (const auto& t : tracks) p0.push_back(t.p);
      std::vector<uint8_t> ok, ok_back;
      std::vector<float> err;
      const cv::Size win(21, 21);
      cv::calcOpticalFlowPyrLK(prev, img, p0, p1, ok, err, win, 3);
      cv::calcOpticalFlowPyrLK(img, prev, p1, back, ok_back, err, win, 3);
      std::vector<Track> kept;
      for (size_t k = 0; k < tracks.size(); ++k) {
        const bool inside = p1[k].x >= 0 && p1[k].y >= 0 && p1[k].x < img.cols && p1[k].y < img.rows;
        const double fb = std::hypot(back[k].x - p0[k].x, back[k].y - p0[k].y);
        if (ok[k] && ok_back[k] && inside && fb < 0.5)
          kept.push_back({p1[k], tracks[k].length + 1});
        else
          st.ended_lengths.push_back(tracks[k].length);
      }
      st.tracked_per_frame.push_back(static_cast<int>(kept.size()));
      tracks.swap(kept);
    }
    replenish(img, tracks, target);
    img.copyTo(prev);
  }
  for (const auto& t : tracks) st.ended_lengths.push_back(t.length);
  if (st.tracked_per_frame.empty()) return st;
  std::vector<int> sorted = st.tracked_per_frame;
  std::sort(sorted.begin(), sorted.end());
  st.median_tracked = sorted[sorted.size() / 2];
  st.min_tracked = sorted.front();
  // Tracks weighted by the frames they cover: of the feature-frames, how
  // many belong to tracks of >= 10 frames.
  long covered = 0, covered_long = 0;
  for (int len : st.ended_lengths) {
    covered += len;
    if (len >= 10) covered_long += len;
  }
  std::vector<int> lengths = st.ended_lengths;
  std::sort(lengths.begin(), lengths.end());
  st.median_length = lengths[lengths.size() / 2];
  st.p90_length = lengths[lengths.size() * 9 / 10];
  st.long_share = static_cast<double>(covered_long) / static_cast<double>(covered);
  return st;
}

/// Renders cam0 frames [first, last) of a setup.
std::function<bool(cv::Mat&)> rendered(const SimSetup& setup, const FrameRenderer& renderer, size_t first, size_t last) {
  auto i = std::make_shared<size_t>(first);
  return [&setup, &renderer, i, last](cv::Mat& img) {
    if (*i >= last || *i >= setup.frame_times_ns.size()) return false;
    img = renderer.render(0, setup.time_of(setup.frame_times_ns[*i]), *i);
    ++*i;
    return true;
  };
}

}  // namespace

TEST_CASE("FAST + KLT keep >= 150 features per frame with long tracks on a medium preset") {
  SimOptions o;
  o.out_dir = "unused";
  o.preset = Preset::Medium;
  o.duration_s = 5.0;
  o.seed = 3;
  const SimSetup setup = prepare_simulation(o);
  const FrameRenderer renderer(*setup.scene, setup.calibration, setup.trajectory, o.effects, o.seed);
  // 3 s of motion right after the 2 s rest: 60 frames at 20 Hz.
  const TrackStats st = track(rendered(setup, renderer, 40, 100));
  MESSAGE("medium preset, " << st.str() << "; motion " << to_string(setup.motion));
  REQUIRE(st.tracked_per_frame.size() >= 50);
  CHECK(st.median_tracked >= 150);
  CHECK(st.min_tracked >= 80);
  CHECK(st.long_share >= 0.5);
}

TEST_CASE("FAST + KLT keep >= 150 features per frame with long tracks on the real motion of V1_02_medium") {
  const std::string gt = std::string(CRVIOS_SHARED_DATA_DIR) + "/euroc/groundtruth/V1_02_medium.csv";
  if (!std::filesystem::exists(gt)) {
    MESSAGE("SKIPPED: shared EuRoC ground truth not found at " << gt);
    return;
  }
  SimOptions o;
  o.out_dir = "unused";
  o.trajectory_path = gt;
  o.duration_s = 30.0;
  const SimSetup setup = prepare_simulation(o);
  const FrameRenderer renderer(*setup.scene, setup.calibration, setup.trajectory, o.effects, o.seed);
  // 2 s from 24 s into the file, where the drone flies its medium loops
  // (kept short: rendering is most of this test's time).
  REQUIRE(setup.frame_times_ns.size() > 520);
  const TrackStats st = track(rendered(setup, renderer, 480, 520));
  const MotionStats m =
      measure_motion(setup.trajectory, setup.time_of(setup.frame_times_ns[480]), setup.time_of(setup.frame_times_ns[519]));
  MESSAGE("V1_02_medium motion, " << st.str() << "; motion of the segment " << to_string(m));
  REQUIRE(st.tracked_per_frame.size() >= 35);
  CHECK(m.speed.mean > 0.5);  // the segment does move
  CHECK(st.median_tracked >= 150);
  CHECK(st.min_tracked >= 80);
  CHECK(st.long_share >= 0.5);
}

// A measurement, not a check: run with
//   CRVIOS_TRACK_DATASET=DATA/sim/V1_02 test_sim --no-skip -tc='*benchmark*'
TEST_CASE("benchmark: FAST + KLT on a whole rendered sequence (CRVIOS_TRACK_DATASET)" * doctest::skip()) {
  const char* dir = std::getenv("CRVIOS_TRACK_DATASET");
  if (!dir) {
    MESSAGE("SKIPPED: set CRVIOS_TRACK_DATASET to a EuRoC folder");
    return;
  }
  crvios::dataset::OpenOptions open;
  open.cameras = 1;
  auto ds = crvios::dataset::EurocDataset::open(dir, open);
  crvios::dataset::Event e;
  const TrackStats st = track([&](cv::Mat& img) {
    while (ds.next(e))
      if (e.kind == crvios::dataset::Event::Kind::Frame) {
        img = e.frame.images[0];
        return true;
      }
    return false;
  });
  MESSAGE(std::string(dir) << ": " << st.str());
}
