// Bad bags: each is a clear error naming the bag and the topic (and the
// message where there is one), or a counted skip, as for ASL folders.
#include <doctest/doctest.h>

#include "crvios/host/dataset/sequence.hpp"
#include "crvios/ros/bag.hpp"
#include "fixture.hpp"

#include <rosbag/bag.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <std_msgs/String.h>

#include <filesystem>

namespace fs = std::filesystem;
namespace t = crvios::test;
using crvios::dataset::OpenOptions;

namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

ros::Time ros_time(int64_t t_ns) {
  ros::Time time;
  time.fromNSec(static_cast<uint64_t>(t_ns));
  return time;
}

struct BagRecipe {
  template <class F>
  static BagRecipe with(F&& change) {
    BagRecipe r;
    change(r);
    return r;
  }
  int frames = 6;
  std::string encoding = "mono8";
  int channels = 1;
  int bytes_per_channel = 1;
  bool imu_swapped = false;       // IMU messages 3 and 4 written in the wrong order
  bool cam1_as_string = false;    // /cam1/image_raw of type std_msgs/String
  bool without_imu = false;
};

/// 64x48 images at 20 Hz from kT0 on cam0/cam1, IMU at 200 Hz: the fixture's set.
std::string write_bag(const std::string& name, const BagRecipe& r) {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "bag_broken";
  fs::create_directories(dir);
  const std::string path = (dir / (name + ".bag")).string();
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  for (int f = 0; f < r.frames; ++f) {
    const int64_t t_ns = t::kT0 + f * t::kFramePeriod;
    for (int k = 0; k < 2; ++k) {
      const std::string topic = k == 0 ? "/cam0/image_raw" : "/cam1/image_raw";
      if (k == 1 && r.cam1_as_string) {
        std_msgs::String s;
        s.data = "not an image";
        bag.write(topic, ros_time(t_ns), s);
        continue;
      }
      sensor_msgs::Image img;
      img.header.stamp = ros_time(t_ns);
      img.width = 64;
      img.height = 48;
      img.encoding = r.encoding;
      img.step = static_cast<uint32_t>(64 * r.channels * r.bytes_per_channel);
      img.data.assign(static_cast<size_t>(img.step) * 48, static_cast<uint8_t>(40 + f));
      bag.write(topic, ros_time(t_ns), img);
    }
  }
  if (!r.without_imu) {
    const int samples = (r.frames - 1) * static_cast<int>(t::kFramePeriod / t::kImuPeriod) + 1;
    for (int k = 0; k < samples; ++k) {
      const int index = r.imu_swapped && (k == 2 || k == 3) ? 5 - k : k;
      const crvios::dataset::ImuSample s = t::test_imu(index);
      sensor_msgs::Imu msg;
      msg.header.stamp = ros_time(s.t_ns);
      msg.angular_velocity.x = s.gyro_i.x();
      msg.angular_velocity.y = s.gyro_i.y();
      msg.angular_velocity.z = s.gyro_i.z();
      msg.linear_acceleration.x = s.accel_i.x();
      msg.linear_acceleration.y = s.accel_i.y();
      msg.linear_acceleration.z = s.accel_i.z();
      bag.write("/imu0", ros_time(t::kT0 + k * t::kImuPeriod), msg);
    }
  }
  bag.close();
  return path;
}

/// The fixture's small sensor.yaml files, the calibration a bag needs.
OpenOptions calibrated() {
  static const t::TestSet calib = t::make_test_set("bag_calibration", 2);
  OpenOptions o;
  o.calibration_dir = calib.root;
  return o;
}

std::string open_error(const std::string& bag, const OpenOptions& options) {
  return t::input_error([&] { crvios::bag::open_bag(bag, options); });
}

}  // namespace

TEST_CASE("a well-formed bag streams its frames and IMU samples") {
  const auto seq = crvios::bag::open_bag(write_bag("good", {}), calibrated());
  CHECK(seq->frame_count() == 6);
  CHECK(seq->imu_count() == 51);
  CHECK(seq->groundtruth().empty());
  crvios::dataset::Event e;
  size_t frames = 0;
  while (seq->next(e))
    if (e.kind == crvios::dataset::Event::Kind::Frame) {
      REQUIRE(e.frame.images.size() == 2);
      CHECK(e.frame.images[0].at<uint8_t>(0, 0) == 40 + frames);
      CHECK(contains(e.frame.paths[1], "good.bag:/cam1/image_raw:" + std::to_string(frames + 1)));
      ++frames;
    }
  CHECK(frames == 6);
}

TEST_CASE("bad bags: errors naming the bag, the topic and the message") {
  SUBCASE("no calibration given") {
    const std::string msg = open_error(write_bag("nocal", {}), {});
    CHECK(contains(msg, "nocal.bag: has no calibration of its own"));
    CHECK(contains(msg, "--calib"));
  }
  SUBCASE("missing topic") {
    OpenOptions o = calibrated();
    o.topics.imu = "/imu1";
    const std::string msg = open_error(write_bag("notopic", {}), o);
    CHECK(contains(msg, "notopic.bag: no topic /imu1 (profile dataset.topics.imu)"));
    CHECK(contains(msg, "/imu0 (sensor_msgs/Imu)"));
  }
  SUBCASE("a camera topic of another type") {
    const std::string msg = open_error(write_bag("wrongtype", BagRecipe::with([](BagRecipe& r) { r.cam1_as_string = true; })), calibrated());
    CHECK(contains(msg, "topic /cam1/image_raw (dataset.topics.cam1) is std_msgs/String, expected sensor_msgs/Image"));
  }
  SUBCASE("unsorted IMU stamps") {
    const std::string msg = open_error(write_bag("unsorted", BagRecipe::with([](BagRecipe& r) { r.imu_swapped = true; })), calibrated());
    CHECK(contains(msg, "unsorted.bag:/imu0:4: header stamp"));
    CHECK(contains(msg, "must be in stamp order"));
  }
  SUBCASE("16-bit images") {
    const std::string msg =
        open_error(write_bag("mono16", BagRecipe::with([](BagRecipe& r) {
                          r.encoding = "mono16";
                          r.bytes_per_channel = 2;
                        })), calibrated());
    CHECK(contains(msg, "mono16.bag:/cam0/image_raw:1"));
    CHECK(contains(msg, "encoding mono16 (listed at"));
  }
  SUBCASE("an encoding crvios does not read") {
    const std::string msg = open_error(write_bag("bayer", BagRecipe::with([](BagRecipe& r) { r.encoding = "bayer_rggb8"; })), calibrated());
    CHECK(contains(msg, "bayer.bag:/cam0/image_raw:1: encoding 'bayer_rggb8'"));
  }
  SUBCASE("a bag without the IMU topic") {
    const std::string msg = open_error(write_bag("noimu", BagRecipe::with([](BagRecipe& r) { r.without_imu = true; })), calibrated());
    CHECK(contains(msg, "no topic /imu0"));
  }
  SUBCASE("not a bag") {
    const std::string path = std::string(CRVIOS_TEST_TMP_DIR) + "/bag_broken/text.bag";
    t::write_bytes(path, "hello");
    CHECK(contains(open_error(path, calibrated()), "text.bag: cannot be read as a ROS 1 bag"));
  }
}

TEST_CASE("colour images are decoded to grey and counted") {
  const auto seq = crvios::bag::open_bag(write_bag("bgr", BagRecipe::with([](BagRecipe& r) {
    r.encoding = "bgr8";
    r.channels = 3;
  })), calibrated());
  CHECK(seq->skips().colour_images == 12);
  crvios::dataset::Event e;
  while (seq->next(e))
    if (e.kind == crvios::dataset::Event::Kind::Frame) CHECK(e.frame.images[0].type() == CV_8UC1);
  CHECK(seq->skips().colour_images == 12);
}
