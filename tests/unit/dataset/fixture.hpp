// Small EuRoC folders written into the test temp dir, made with the writer
// helpers, so that each test can break one thing in an otherwise valid set.
#pragma once

#include "crvios/host/dataset/euroc.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/dataset/euroc_writer.hpp"

#include <doctest/doctest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace crvios::test {

inline constexpr int64_t kT0 = 1'403'715'273'262'142'976;  // a EuRoC-like epoch
inline constexpr int64_t kFramePeriod = 50'000'000;           // 20 Hz
inline constexpr int64_t kImuPeriod = 5'000'000;              // 200 Hz

/// The EuRoC rig shrunk to 64x48 pixels so that tests write small PNGs.
inline Calibration small_calibration() {
  Calibration c = Calibration::euroc();
  for (CameraCalibration& cam : c.cameras) {
    cam.width = 64;
    cam.height = 48;
  }
  return c;
}

inline cv::Mat test_image(int width, int height, int seed) {
  cv::Mat m(height, width, CV_8UC1);
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c) m.at<uint8_t>(r, c) = static_cast<uint8_t>((r * 7 + c * 3 + seed * 11) & 0xff);
  return m;
}

inline dataset::ImuSample test_imu(int k) {
  dataset::ImuSample s;
  s.t_ns = kT0 + k * kImuPeriod;
  s.gyro_i = Eigen::Vector3d(0.01 * k, -0.002 * k, 0.1 / (k + 1));
  s.accel_i = Eigen::Vector3d(9.81 + 0.001 * k, 0.1, -0.3 + 1e-7 * k);
  return s;
}

struct TestSet {
  std::string root;
  dataset::EurocLayout layout;
  int frames = 0;
  int imu = 0;
  std::string cam_csv(int k) const { return layout.cam_dir(k) + "/data.csv"; }
  std::string imu_csv() const { return layout.imu_dir() + "/data.csv"; }
  std::string png(int cam, int frame) const {
    return layout.cam_data_dir(cam) + "/" + dataset::euroc_image_filename(kT0 + frame * kFramePeriod);
  }
};

/// A valid stereo set: `frames` frames at 20 Hz from kT0, IMU at 200 Hz
/// from kT0 to the last frame.
inline TestSet make_test_set(const std::string& name, int frames = 6, bool groundtruth = false) {
  TestSet s;
  s.root = std::string(CRVIOS_TEST_TMP_DIR) + "/dataset/" + name;
  std::filesystem::remove_all(s.root);
  s.layout = dataset::create_euroc_layout(s.root, 2, groundtruth);
  const Calibration cal = small_calibration();
  dataset::write_calibration(s.layout, cal, groundtruth);
  for (int k = 0; k < 2; ++k) {
    dataset::CameraCsvWriter w(s.layout.cam_dir(k));
    for (int f = 0; f < frames; ++f) w.write_frame(kT0 + f * kFramePeriod, test_image(64, 48, f + 100 * k));
    w.close();
  }
  dataset::ImuCsvWriter imu(s.layout.imu_dir());
  s.imu = static_cast<int>((frames - 1) * kFramePeriod / kImuPeriod) + 1;
  for (int k = 0; k < s.imu; ++k) imu.add(test_imu(k));
  imu.close();
  s.frames = frames;
  return s;
}

inline std::vector<std::string> read_lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

inline void write_lines(const std::string& path, const std::vector<std::string>& lines) {
  std::ofstream out(path, std::ios::trunc);
  for (const std::string& l : lines) out << l << "\n";
}

/// Replaces line `number` (1-based) of a file.
inline void replace_line(const std::string& path, size_t number, const std::string& text) {
  std::vector<std::string> lines = read_lines(path);
  lines.at(number - 1) = text;
  write_lines(path, lines);
}

inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream b;
  b << in.rdbuf();
  return b.str();
}

/// The message of the InputError that f throws; fails the test otherwise.
template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    FAIL_CHECK("expected InputError, got another exception: " << e.what());
    return "";
  }
  FAIL_CHECK("expected InputError, nothing thrown");
  return "";
}

/// Streams the whole set; returns the events.
inline std::vector<dataset::Event> stream_all(dataset::EurocDataset& d) {
  std::vector<dataset::Event> events;
  dataset::Event e;
  while (d.next(e)) events.push_back(e);
  return events;
}

inline size_t count_frames(const std::vector<dataset::Event>& events) {
  size_t n = 0;
  for (const dataset::Event& e : events) n += e.kind == dataset::Event::Kind::Frame;
  return n;
}

}  // namespace crvios::test
