// The rendered images are trackable: FAST corners tracked frame to frame by
// pyramidal KLT (OpenCV, forward-backward checked) on a medium preset keep
// hundreds of features per frame with long tracks.
#include <doctest/doctest.h>

#include "crvios/host/sim/simulator.hpp"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>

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
  std::vector<Track> tracks;
  std::vector<int> tracked_per_frame, ended_lengths;
  cv::Mat prev;
  const size_t target = 300;
  for (size_t i = 40; i < 100 && i < setup.frame_times_ns.size(); ++i) {
    const cv::Mat img = renderer.render(0, setup.time_of(setup.frame_times_ns[i]), i);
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
          ended_lengths.push_back(tracks[k].length);
      }
      tracked_per_frame.push_back(static_cast<int>(kept.size()));
      tracks.swap(kept);
    }
    replenish(img, tracks, target);
    prev = img;
  }
  for (const auto& t : tracks) ended_lengths.push_back(t.length);
  REQUIRE(tracked_per_frame.size() >= 50);
  std::vector<int> sorted = tracked_per_frame;
  std::sort(sorted.begin(), sorted.end());
  const int median_tracked = sorted[sorted.size() / 2], min_tracked = sorted.front();
  // Tracks weighted by the frames they cover: of the feature-frames, how
  // many belong to tracks of >= 10 frames.
  long covered = 0, covered_long = 0;
  for (int len : ended_lengths) {
    covered += len;
    if (len >= 10) covered_long += len;
  }
  std::sort(ended_lengths.begin(), ended_lengths.end());
  const int median_length = ended_lengths[ended_lengths.size() / 2];
  const double long_share = static_cast<double>(covered_long) / static_cast<double>(covered);
  MESSAGE("medium preset, 60 frames: tracked per frame median " << median_tracked << ", min " << min_tracked
                                                                << "; median track length " << median_length
                                                                << " frames; share of observations in tracks >= 10 "
                                                                   "frames "
                                                                << long_share << "; motion "
                                                                << to_string(setup.motion));
  CHECK(median_tracked >= 150);
  CHECK(min_tracked >= 80);
  CHECK(long_share >= 0.5);
}
