// The reader on crafted broken datasets: each test breaks one thing in a
// valid set and checks the error (file, line, column) or the counted skip.
#include <doctest/doctest.h>

#include "fixture.hpp"

#include <filesystem>

using crvios::dataset::EurocDataset;
using crvios::dataset::Event;
namespace t = crvios::test;
namespace fs = std::filesystem;

namespace {

bool contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return true;
  MESSAGE("'" << part << "' not in: " << text);
  return false;
}

}  // namespace

TEST_CASE("valid crafted set streams every frame and sample") {
  t::TestSet s = t::make_test_set("valid");
  EurocDataset d = EurocDataset::open(s.root);
  CHECK(d.frame_count() == static_cast<size_t>(s.frames));
  CHECK(d.imu_count() == static_cast<size_t>(s.imu));
  CHECK(d.warnings().empty());
  const auto events = t::stream_all(d);
  CHECK(t::count_frames(events) == static_cast<size_t>(s.frames));
  CHECK(events.size() == static_cast<size_t>(s.frames + s.imu));
  // Each frame follows the IMU sample of the same time.
  for (size_t k = 1; k < events.size(); ++k)
    if (events[k].kind == Event::Kind::Frame) {
      CHECK(events[k - 1].kind == Event::Kind::Imu);
      CHECK(events[k - 1].imu.t_ns == events[k].frame.t_ns);
    }
  // Pixels come back as written.
  REQUIRE(events[1].kind == Event::Kind::Frame);
  CHECK(cv::norm(events[1].frame.images[0], t::test_image(64, 48, 0), cv::NORM_INF) == 0);
  CHECK(cv::norm(events[1].frame.images[1], t::test_image(64, 48, 100), cv::NORM_INF) == 0);
}

TEST_CASE("missing folders and files name the path and what was expected") {
  SUBCASE("no such root") {
    const std::string msg = t::input_error([] { EurocDataset::open(std::string(CRVIOS_TEST_TMP_DIR) + "/nope"); });
    CHECK(contains(msg, "/nope"));
    CHECK(contains(msg, "missing folder"));
  }
  SUBCASE("missing imu0") {
    t::TestSet s = t::make_test_set("no_imu");
    fs::remove_all(s.layout.imu_dir());
    const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
    CHECK(contains(msg, "mav0/imu0"));
    CHECK(contains(msg, "missing folder"));
  }
  SUBCASE("missing imu0/data.csv") {
    t::TestSet s = t::make_test_set("no_imu_csv");
    fs::remove(s.imu_csv());
    const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
    CHECK(contains(msg, "imu0/data.csv"));
    CHECK(contains(msg, "missing file"));
  }
  SUBCASE("missing cam1 in stereo, fine in mono") {
    t::TestSet s = t::make_test_set("no_cam1");
    fs::remove_all(s.layout.cam_dir(1));
    CHECK(contains(t::input_error([&] { EurocDataset::open(s.root); }), "mav0/cam1"));
    crvios::dataset::OpenOptions mono;
    mono.cameras = 1;
    CHECK(EurocDataset::open(s.root, mono).frame_count() == static_cast<size_t>(s.frames));
  }
  SUBCASE("missing sensor.yaml") {
    t::TestSet s = t::make_test_set("no_yaml");
    fs::remove(s.layout.cam_dir(0) + "/sensor.yaml");
    CHECK(contains(t::input_error([&] { EurocDataset::open(s.root); }), "cam0/sensor.yaml"));
  }
}

TEST_CASE("unsorted and duplicate timestamps: file and line") {
  SUBCASE("unsorted cam0") {
    t::TestSet s = t::make_test_set("unsorted_cam");
    auto lines = t::read_lines(s.cam_csv(0));
    std::swap(lines[2], lines[3]);  // data rows 2 and 3 = file lines 3 and 4
    t::write_lines(s.cam_csv(0), lines);
    const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
    CHECK(contains(msg, "cam0/data.csv:4:"));
    CHECK(contains(msg, "sorted"));
  }
  SUBCASE("unsorted imu") {
    t::TestSet s = t::make_test_set("unsorted_imu");
    auto lines = t::read_lines(s.imu_csv());
    std::swap(lines[10], lines[11]);
    t::write_lines(s.imu_csv(), lines);
    const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
    CHECK(contains(msg, "imu0/data.csv:12:"));
    CHECK(contains(msg, "line 11"));
  }
  SUBCASE("duplicate imu") {
    t::TestSet s = t::make_test_set("dup_imu");
    auto lines = t::read_lines(s.imu_csv());
    lines[6] = lines[5];
    t::write_lines(s.imu_csv(), lines);
    const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
    CHECK(contains(msg, "imu0/data.csv:7:"));
    CHECK(contains(msg, "duplicate timestamp"));
  }
  SUBCASE("duplicate cam1") {
    t::TestSet s = t::make_test_set("dup_cam");
    auto lines = t::read_lines(s.cam_csv(1));
    lines.insert(lines.begin() + 3, lines[2]);
    t::write_lines(s.cam_csv(1), lines);
    const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
    CHECK(contains(msg, "cam1/data.csv:4:"));
    CHECK(contains(msg, "duplicate"));
  }
}

TEST_CASE("bad numbers and column counts: file, line and column") {
  t::TestSet s = t::make_test_set("bad_numbers");
  const std::string ts = std::to_string(t::kT0 + 4 * t::kImuPeriod);
  SUBCASE("NaN gyro") {
    t::replace_line(s.imu_csv(), 6, ts + ",0.1,nan,0.3,9.8,0,0");
    const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
    CHECK(contains(msg, "imu0/data.csv:6:"));
    CHECK(contains(msg, "column 3 (w_RS_S_y"));
    CHECK(contains(msg, "finite"));
  }
  SUBCASE("inf accel") {
    t::replace_line(s.imu_csv(), 6, ts + ",0.1,0.2,0.3,9.8,inf,0");
    CHECK(contains(t::input_error([&] { EurocDataset::open(s.root); }), "column 6 (a_RS_S_y"));
  }
  SUBCASE("garbage number") {
    t::replace_line(s.imu_csv(), 6, ts + ",0.1,0.2,0.3x,9.8,0,0");
    const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
    CHECK(contains(msg, "imu0/data.csv:6:"));
    CHECK(contains(msg, "'0.3x'"));
  }
  SUBCASE("bad timestamp") {
    t::replace_line(s.cam_csv(0), 2, "14037x,a.png");
    CHECK(contains(t::input_error([&] { EurocDataset::open(s.root); }), "cam0/data.csv:2: column 1 (timestamp"));
  }
  SUBCASE("wrong column count") {
    t::replace_line(s.imu_csv(), 6, ts + ",0.1,0.2,0.3,9.8,0");
    const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
    CHECK(contains(msg, "imu0/data.csv:6:"));
    CHECK(contains(msg, "expected 7"));
    CHECK(contains(msg, "found 6"));
  }
}

TEST_CASE("missing, corrupt and truncated PNGs are counted, logged skips") {
  SUBCASE("missing PNG") {
    t::TestSet s = t::make_test_set("missing_png");
    fs::remove(s.png(0, 2));
    EurocDataset d = EurocDataset::open(s.root);
    CHECK(d.skips().missing_images == 1);
    CHECK(d.frame_count() == static_cast<size_t>(s.frames - 1));
    REQUIRE(d.warnings().size() == 1);
    CHECK(contains(d.warnings()[0], "cam0/data.csv:4:"));
    CHECK(contains(d.warnings()[0], "missing"));
    CHECK(t::count_frames(t::stream_all(d)) == static_cast<size_t>(s.frames - 1));
  }
  SUBCASE("corrupt PNG (garbage bytes)") {
    t::TestSet s = t::make_test_set("corrupt_png");
    t::write_bytes(s.png(1, 3), "this is not an image");
    EurocDataset d = EurocDataset::open(s.root);
    CHECK(d.frame_count() == static_cast<size_t>(s.frames));  // found when decoded
    const auto events = t::stream_all(d);
    CHECK(t::count_frames(events) == static_cast<size_t>(s.frames - 1));
    CHECK(d.skips().unreadable_images == 1);
    REQUIRE(d.warnings().size() == 1);
    CHECK(contains(d.warnings()[0], "cam1/data.csv:5:"));
    CHECK(contains(d.warnings()[0], "cannot be decoded"));
    // A second pass skips it again without counting it twice.
    d.rewind();
    CHECK(t::count_frames(t::stream_all(d)) == static_cast<size_t>(s.frames - 1));
    CHECK(d.skips().unreadable_images == 1);
    CHECK(d.warnings().size() == 1);
  }
  SUBCASE("truncated PNG (valid header, cut data)") {
    t::TestSet s = t::make_test_set("truncated_png");
    const std::string bytes = t::read_bytes(s.png(0, 1));
    t::write_bytes(s.png(0, 1), bytes.substr(0, 60));
    EurocDataset d = EurocDataset::open(s.root);
    CHECK(t::count_frames(t::stream_all(d)) == static_cast<size_t>(s.frames - 1));
    CHECK(d.skips().unreadable_images == 1);
  }
}

TEST_CASE("a cam1 frame missing from its index costs one counted stereo frame") {
  t::TestSet s = t::make_test_set("cam1_missing_row");
  auto lines = t::read_lines(s.cam_csv(1));
  lines.erase(lines.begin() + 3);  // frame 2
  t::write_lines(s.cam_csv(1), lines);
  EurocDataset d = EurocDataset::open(s.root);
  CHECK(d.skips().unpaired_frames == 1);
  CHECK(d.frame_count() == static_cast<size_t>(s.frames - 1));
  REQUIRE(d.warnings().size() == 1);
  CHECK(contains(d.warnings()[0], "cam0/data.csv:4:"));
  CHECK(contains(d.warnings()[0], "no cam1 frame"));
  const auto events = t::stream_all(d);
  for (const Event& e : events)
    if (e.kind == Event::Kind::Frame) CHECK(e.frame.t_ns != t::kT0 + 2 * t::kFramePeriod);
}

TEST_CASE("stereo pairing tolerates a few hundred ns, not more") {
  t::TestSet s = t::make_test_set("pair_tolerance");
  // cam1 frame 1 stamped 300 ns late (image renamed with it), frame 3 2 us late.
  for (const auto& [frame, offset] : {std::pair{1, 300}, std::pair{3, 2000}}) {
    const int64_t t1 = t::kT0 + frame * t::kFramePeriod + offset;
    const std::string name = crvios::dataset::euroc_image_filename(t1);
    fs::rename(s.png(1, frame), s.layout.cam_data_dir(1) + "/" + name);
    t::replace_line(s.cam_csv(1), static_cast<size_t>(frame + 2), std::to_string(t1) + "," + name);
  }
  EurocDataset d = EurocDataset::open(s.root);
  CHECK(d.frame_count() == static_cast<size_t>(s.frames - 1));
  CHECK(d.skips().unpaired_frames == 2);  // cam0 and cam1 entries of frame 3
  CHECK(d.frame_times_ns()[1] == t::kT0 + t::kFramePeriod);  // cam0 time is the frame time
}

TEST_CASE("an image of the wrong size is an error naming the file") {
  t::TestSet s = t::make_test_set("wrong_size");
  cv::imwrite(s.png(1, 2), t::test_image(32, 24, 0));
  const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
  CHECK(contains(msg, s.png(1, 2)));
  CHECK(contains(msg, "32x24"));
  CHECK(contains(msg, "64x48"));
  CHECK(contains(msg, "(listed at "));
  CHECK(contains(msg, "cam1/data.csv:4)"));
}

TEST_CASE("bad sensor.yaml: file, line and key") {
  t::TestSet s = t::make_test_set("bad_yaml");
  const std::string cam0 = s.layout.cam_dir(0) + "/sensor.yaml";
  auto lines = t::read_lines(cam0);
  size_t intr = 0;
  for (size_t k = 0; k < lines.size(); ++k)
    if (lines[k].rfind("intrinsics:", 0) == 0) intr = k;
  REQUIRE(intr > 0);
  SUBCASE("too few intrinsics; line numbers count the %YAML line") {
    lines[intr] = "intrinsics: [458.6, 457.3, 367.2]";
    t::write_lines(cam0, lines);
    const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
    CHECK(contains(msg, "cam0/sensor.yaml:" + std::to_string(intr + 1) + ":"));
    CHECK(contains(msg, "'intrinsics'"));
    CHECK(contains(msg, "found 3 values"));
  }
  SUBCASE("missing key") {
    lines.erase(lines.begin() + static_cast<long>(intr));
    t::write_lines(cam0, lines);
    CHECK(contains(t::input_error([&] { EurocDataset::open(s.root); }), "missing key 'intrinsics'"));
  }
  SUBCASE("NaN noise density") {
    const std::string imu = s.layout.imu_dir() + "/sensor.yaml";
    auto il = t::read_lines(imu);
    for (std::string& l : il)
      if (l.rfind("gyroscope_noise_density:", 0) == 0) l = "gyroscope_noise_density: .nan";
    t::write_lines(imu, il);
    CHECK(contains(t::input_error([&] { EurocDataset::open(s.root); }), "'gyroscope_noise_density'"));
  }
  SUBCASE("unknown distortion model") {
    for (std::string& l : lines)
      if (l.rfind("distortion_model:", 0) == 0) l = "distortion_model: fisheye62";
    t::write_lines(cam0, lines);
    CHECK(contains(t::input_error([&] { EurocDataset::open(s.root); }), "fisheye62"));
  }
  SUBCASE("YAML syntax error") {
    lines[intr] = "intrinsics: [458.6, 457.3";
    t::write_lines(cam0, lines);
    CHECK(contains(t::input_error([&] { EurocDataset::open(s.root); }), "cam0/sensor.yaml"));
  }
  SUBCASE("not a rotation") {
    for (size_t k = 0; k < lines.size(); ++k)
      if (lines[k].find("data: [") != std::string::npos) {
        lines[k] = "  data: [2.0, 0, 0, 0,";
        break;
      }
    t::write_lines(cam0, lines);
    CHECK(contains(t::input_error([&] { EurocDataset::open(s.root); }), "not a rotation"));
  }
}

TEST_CASE("frames outside the IMU time span are counted, logged skips; none inside is an error") {
  t::TestSet s = t::make_test_set("imu_short", 8);
  auto lines = t::read_lines(s.imu_csv());
  // The IMU starts after frame 0 and ends ~125 ms before the last frame.
  lines.erase(lines.begin() + 1, lines.begin() + 3);
  lines.resize(lines.size() - 25);
  t::write_lines(s.imu_csv(), lines);
  EurocDataset d = EurocDataset::open(s.root);
  CHECK(d.frame_count() == 4);
  CHECK(d.skips().frames_outside_imu == 4);
  REQUIRE(d.warnings().size() == 4);
  CHECK(contains(d.warnings()[0], "cam0/data.csv:2: frame " + std::to_string(t::kT0) + " lies before the first IMU"));
  CHECK(contains(d.warnings()[3], "cam0/data.csv:9:"));
  CHECK(contains(d.warnings()[3], "after the last IMU sample"));
  CHECK(d.frame_times_ns().front() == t::kT0 + t::kFramePeriod);
  CHECK(t::count_frames(t::stream_all(d)) == 4);

  // Camera clock 100 s ahead of the IMU's: not one frame can be used.
  for (int k = 0; k < 2; ++k) {
    auto cam = t::read_lines(s.cam_csv(k));
    for (size_t i = 1; i < cam.size(); ++i)
      cam[i] = std::to_string(std::stoll(cam[i].substr(0, cam[i].find(','))) + 100'000'000'000) +
               cam[i].substr(cam[i].find(','));
    t::write_lines(s.cam_csv(k), cam);
  }
  const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
  CHECK(contains(msg, "imu0/data.csv: no frame lies within the IMU samples' time span"));
  CHECK(contains(msg, "cam0/data.csv:2"));
}

TEST_CASE("IMU rows beyond any IMU's range are skipped with their line; a clipped axis is warned about") {
  SUBCASE("implausible values") {
    t::TestSet s = t::make_test_set("imu_absurd");
    const auto lines = t::read_lines(s.imu_csv());
    std::string row = lines.at(10);
    row = row.substr(0, row.rfind(',')) + ",1e300";
    t::replace_line(s.imu_csv(), 11, row);
    EurocDataset d = EurocDataset::open(s.root);
    CHECK(d.skips().imu_implausible == 1);
    CHECK(d.imu_count() == static_cast<size_t>(s.imu - 1));
    REQUIRE(d.warnings().size() == 1);
    CHECK(contains(d.warnings()[0], "imu0/data.csv:11: IMU sample at"));
    CHECK(contains(d.warnings()[0], "sample skipped"));
    for (const Event& e : t::stream_all(d))
      if (e.kind == Event::Kind::Imu) CHECK(e.imu.accel_i.cwiseAbs().maxCoeff() < 100);
  }
  SUBCASE("saturated gyro") {
    t::TestSet s = t::make_test_set("imu_saturated");
    auto lines = t::read_lines(s.imu_csv());
    for (size_t i = 5; i < 12; ++i) {
      const size_t c1 = lines[i].find(','), c2 = lines[i].find(',', c1 + 1);
      lines[i] = lines[i].substr(0, c1) + ",34.9066" + lines[i].substr(c2);
    }
    t::write_lines(s.imu_csv(), lines);
    EurocDataset d = EurocDataset::open(s.root);
    CHECK(d.skips().imu_saturated == 7);
    CHECK(d.imu_count() == static_cast<size_t>(s.imu));  // kept: the readings are real, only clipped
    REQUIRE(d.warnings().size() == 1);
    CHECK(contains(d.warnings()[0], "imu0/data.csv:6-12: gyro x stays at its largest magnitude 34.9066"));
  }
  SUBCASE("a large but unclipped reading is no saturation") {
    t::TestSet s = t::make_test_set("imu_peak");
    auto lines = t::read_lines(s.imu_csv());
    const size_t c1 = lines[5].find(','), c2 = lines[5].find(',', c1 + 1);
    lines[5] = lines[5].substr(0, c1) + ",34.9066" + lines[5].substr(c2);
    t::write_lines(s.imu_csv(), lines);
    EurocDataset d = EurocDataset::open(s.root);
    CHECK(d.skips().imu_saturated == 0);
    CHECK(d.warnings().empty());
  }
}

TEST_CASE("IMU gaps are counted") {
  t::TestSet s = t::make_test_set("imu_gap", 20);
  auto lines = t::read_lines(s.imu_csv());
  lines.erase(lines.begin() + 50, lines.begin() + 150);  // 0.5 s
  t::write_lines(s.imu_csv(), lines);
  EurocDataset d = EurocDataset::open(s.root);
  CHECK(d.skips().imu_gaps == 1);
  REQUIRE(d.warnings().size() == 1);
  CHECK(contains(d.warnings()[0], "gap of 505"));
}

TEST_CASE("a 16-bit PNG is an error naming the file and its index line; a colour PNG is decoded to grey") {
  SUBCASE("16-bit") {
    t::TestSet s = t::make_test_set("png16");
    cv::Mat deep;
    t::test_image(64, 48, 3).convertTo(deep, CV_16UC1, 16.0);  // a 12-bit camera's range
    cv::imwrite(s.png(0, 3), deep);
    const std::string msg = t::input_error([&] { EurocDataset::open(s.root); });
    CHECK(contains(msg, s.png(0, 3)));
    CHECK(contains(msg, "16-bit PNG (listed at "));
    CHECK(contains(msg, "cam0/data.csv:5)"));
  }
  SUBCASE("colour") {
    t::TestSet s = t::make_test_set("png_colour");
    cv::Mat colour;
    cv::Mat planes[3] = {t::test_image(64, 48, 3), t::test_image(64, 48, 3), t::test_image(64, 48, 3)};
    cv::merge(planes, 3, colour);
    cv::imwrite(s.png(1, 3), colour);
    EurocDataset d = EurocDataset::open(s.root);
    CHECK(d.skips().colour_images == 1);
    REQUIRE(d.warnings().size() == 1);
    CHECK(contains(d.warnings()[0], "cam1/data.csv:5: image"));
    CHECK(contains(d.warnings()[0], "decoded to grey"));
    const auto events = t::stream_all(d);
    CHECK(t::count_frames(events) == static_cast<size_t>(s.frames));
    for (const Event& e : events)
      if (e.kind == Event::Kind::Frame) {
        CHECK(e.frame.images[1].type() == CV_8UC1);
        if (e.frame.t_ns == t::kT0 + 3 * t::kFramePeriod)
          CHECK(cv::norm(e.frame.images[1], t::test_image(64, 48, 3), cv::NORM_INF) <= 1.0);
      }
  }
}

TEST_CASE("empty indexes are errors") {
  t::TestSet s = t::make_test_set("empty");
  t::write_lines(s.imu_csv(), {"#timestamp [ns],w,w,w,a,a,a"});
  CHECK(contains(t::input_error([&] { EurocDataset::open(s.root); }), "lists no IMU sample"));
  t::write_lines(s.cam_csv(0), {"#timestamp [ns],filename"});
  CHECK(contains(t::input_error([&] { EurocDataset::open(s.root); }), "cam0/data.csv: lists no image"));
}

TEST_CASE("images are read when streamed, not at open") {
  t::TestSet s = t::make_test_set("lazy");
  EurocDataset d = EurocDataset::open(s.root);
  // Replaced after open: the stream sees the new pixels, so nothing was cached.
  cv::imwrite(s.png(0, 4), t::test_image(64, 48, 42));
  fs::remove(s.png(1, 5));
  const auto events = t::stream_all(d);
  CHECK(t::count_frames(events) == static_cast<size_t>(s.frames - 1));
  CHECK(d.skips().missing_images == 1);
  REQUIRE(d.warnings().size() == 1);
  CHECK(contains(d.warnings()[0], "removed after the dataset was opened"));
  bool seen = false;
  for (const Event& e : events)
    if (e.kind == Event::Kind::Frame && e.frame.index == 4) {
      seen = true;
      CHECK(cv::norm(e.frame.images[0], t::test_image(64, 48, 42), cv::NORM_INF) == 0);
    }
  CHECK(seen);
}

TEST_CASE("CRLF line ends and spaces after commas are read") {
  t::TestSet s = t::make_test_set("crlf");
  for (const std::string& csv : {s.cam_csv(0), s.cam_csv(1), s.imu_csv()}) {
    auto lines = t::read_lines(csv);
    for (std::string& l : lines) {
      std::string spaced;
      for (char c : l) spaced += c == ',' ? std::string(", ") : std::string(1, c);
      l = spaced + "\r";
    }
    t::write_lines(csv, lines);
  }
  EurocDataset d = EurocDataset::open(s.root);
  CHECK(d.frame_count() == static_cast<size_t>(s.frames));
  CHECK(d.imu_count() == static_cast<size_t>(s.imu));
  CHECK(t::count_frames(t::stream_all(d)) == static_cast<size_t>(s.frames));
}
