// Kalibr camchain-imucam.yaml and imu.yaml as calibration input: the same
// calibration as the sensor.yaml files they are written from, the time
// shift's sign, and every broken file an error naming file, line and key.
#include <doctest/doctest.h>

#include "fixture.hpp"
#include "kalibr_fixture.hpp"

#include <filesystem>

namespace t = crvios::test;
using crvios::Calibration;
using crvios::Distortion;
using crvios::dataset::EurocDataset;
using crvios::dataset::OpenOptions;

namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// Whether one of the dataset's warnings (log.txt lines) holds `part`.
bool warned(const EurocDataset& d, const std::string& part) {
  for (const std::string& w : d.warnings())
    if (contains(w, part)) return true;
  return false;
}

std::string kalibr_dir(const std::string& name) { return std::string(CRVIOS_TEST_TMP_DIR) + "/kalibr/" + name; }

OpenOptions kalibr_options(const t::KalibrFiles& f, bool with_imu = true) {
  OpenOptions o;
  o.kalibr_camchain = f.camchain;
  if (with_imu) o.kalibr_imu = f.imu;
  return o;
}

/// 1-based number of the first line holding `text` at or after line `from`.
size_t line_of(const std::string& path, const std::string& text, size_t from = 1) {
  const auto lines = t::read_lines(path);
  for (size_t k = from - 1; k < lines.size(); ++k)
    if (contains(lines[k], text)) return k + 1;
  FAIL("'" << text << "' not in " << path);
  return 0;
}

void replace_text(const std::string& path, const std::string& from, const std::string& to) {
  std::string text = t::read_bytes(path);
  const size_t at = text.find(from);
  REQUIRE_MESSAGE(at != std::string::npos, "'" << from << "' not in " << path);
  text.replace(at, from.size(), to);
  t::write_bytes(path, text);
}

/// The error of opening the set with the (broken) Kalibr files.
std::string open_error(const t::TestSet& s, const t::KalibrFiles& f, bool with_imu = true) {
  return t::input_error([&] { EurocDataset::open(s.root, kalibr_options(f, with_imu)); });
}

}  // namespace

TEST_CASE("Kalibr files written from the EuRoC calibration give the sensor.yaml calibration") {
  const t::TestSet s = t::make_test_set("kalibr_same", 6);
  const t::KalibrFiles f = t::write_kalibr_from(s.root, kalibr_dir("same"));
  const EurocDataset by_yaml = EurocDataset::open(s.root);
  const EurocDataset by_kalibr = EurocDataset::open(s.root, kalibr_options(f));
  t::check_same_calibration(by_kalibr.calibration(), by_yaml.calibration(), 1e-9);
  // What estimators get: T_i_c, noise, rates.
  const crvios_calibration a = by_kalibr.calibration().to_abi(), b = by_yaml.calibration().to_abi();
  for (uint32_t k = 0; k < 2; ++k)
    for (int j = 0; j < 16; ++j) CHECK(std::abs(a.cameras[k].T_i_c[j] - b.cameras[k].T_i_c[j]) <= 1e-9);
  CHECK(a.cameras[0].time_offset_ns == 0);
  CHECK(by_kalibr.frame_times_ns() == by_yaml.frame_times_ns());
  // cam1's T_cam_imu and T_cn_cnm1 were both written; which one counts is said.
  CHECK(warned(by_kalibr, "cam1.T_cam_imu used; cam1.T_cn_cnm1 agrees"));
}

TEST_CASE("the frame rate, which Kalibr does not give, is the median interval of cam0/data.csv") {
  const t::TestSet s = t::make_test_set("kalibr_rate", 8);
  const t::KalibrFiles f = t::write_kalibr_from(s.root, kalibr_dir("rate"));
  // A frame missing from both cameras leaves one 100 ms interval among 50 ms ones.
  for (int cam = 0; cam < 2; ++cam) {
    auto rows = t::read_lines(s.cam_csv(cam));
    rows.erase(rows.begin() + 4);
    t::write_lines(s.cam_csv(cam), rows);
  }
  const EurocDataset d = EurocDataset::open(s.root, kalibr_options(f));
  CHECK(d.camera_rate_hz() == doctest::Approx(20.0).epsilon(1e-12));
  CHECK(d.calibration().cameras[1].rate_hz == doctest::Approx(20.0).epsilon(1e-12));
}

TEST_CASE("cam1 from T_cn_cnm1 alone equals cam1 from its T_cam_imu") {
  const t::TestSet s = t::make_test_set("kalibr_chain", 6);
  const t::KalibrFiles f = t::write_kalibr_from(s.root, kalibr_dir("chain"));
  const Calibration full = EurocDataset::open(s.root, kalibr_options(f)).calibration();
  // Drop cam1's T_cam_imu (its key and 4 rows).
  auto lines = t::read_lines(f.camchain);
  const size_t cam1 = line_of(f.camchain, "cam1:");
  const size_t at = line_of(f.camchain, "T_cam_imu:", cam1);
  lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(at - 1), lines.begin() + static_cast<std::ptrdiff_t>(at + 4));
  t::write_lines(f.camchain, lines);
  const EurocDataset chained = EurocDataset::open(s.root, kalibr_options(f));
  t::check_same_calibration(chained.calibration(), full, 1e-9);
  CHECK(warned(chained, "cam1 has no T_cam_imu; cam1.T_cn_cnm1"));
}

TEST_CASE("T_cam_imu and T_cn_cnm1 that disagree beyond 1e-6 are refused, naming both keys") {
  const t::TestSet s = t::make_test_set("kalibr_disagree", 6);
  const t::KalibrFiles f = t::write_kalibr_from(s.root, kalibr_dir("disagree"));
  // 1 mm more along x in the chain's translation.
  const size_t chain = line_of(f.camchain, "T_cn_cnm1:");
  auto lines = t::read_lines(f.camchain);
  std::string& row = lines.at(chain);  // first row, "  - [r00, r01, r02, tx]"
  const size_t comma = row.rfind(", ");
  const double tx = std::stod(row.substr(comma + 2, row.size() - comma - 3));
  row = row.substr(0, comma + 2) + std::to_string(tx + 1e-3) + "]";
  t::write_lines(f.camchain, lines);
  const std::string e = open_error(s, f);
  CHECK(contains(e, f.camchain + ":" + std::to_string(chain + 1) + ": key 'cam1.T_cn_cnm1': disagrees with cam1.T_cam_imu"));
  CHECK(contains(e, "remove one of the two keys"));
}

TEST_CASE("equidistant (pinhole-equi) cameras are read with their four coefficients") {
  const t::TestSet s = t::make_test_set("kalibr_equi", 6);
  Calibration c = crvios::dataset::read_euroc_calibration(s.root);
  for (auto& cam : c.cameras) {
    cam.distortion = Distortion::Equidistant;
    cam.distortion_coefficients = {0.01, -0.002, 0.0003, -4e-5};
  }
  const std::string dir = kalibr_dir("equi");
  std::filesystem::create_directories(dir);
  crvios::dataset::write_kalibr_camchain(dir + "/camchain-imucam.yaml", c);
  CHECK(contains(t::read_bytes(dir + "/camchain-imucam.yaml"), "distortion_model: equidistant"));
  const auto read = crvios::dataset::read_kalibr_camchain(dir + "/camchain-imucam.yaml", 2);
  REQUIRE(read.cameras.size() == 2);
  for (const auto& cam : read.cameras) {
    CHECK(cam.distortion == Distortion::Equidistant);
    CHECK(cam.distortion_coefficients == std::vector<double>{0.01, -0.002, 0.0003, -4e-5});
  }
}

TEST_CASE("timeshift_cam_imu: frame times are t_cam + shift, on the IMU clock") {
  const t::TestSet s = t::make_test_set("kalibr_shift", 10);
  const std::vector<int64_t> unshifted = EurocDataset::open(s.root).frame_times_ns();
  constexpr int64_t kShift = 2'500'000;  // 2.5 ms

  SUBCASE("a positive shift moves every frame later; IMU samples stay") {
    const t::KalibrFiles f = t::write_kalibr_from(s.root, kalibr_dir("shift_plus"), {2.5e-3, 2.5e-3});
    EurocDataset d = EurocDataset::open(s.root, kalibr_options(f));
    // The last frame moves past the last IMU sample: not played.
    REQUIRE(d.frame_times_ns().size() == unshifted.size() - 1);
    for (size_t k = 0; k < d.frame_times_ns().size(); ++k) CHECK(d.frame_times_ns()[k] == unshifted[k] + kShift);
    CHECK(d.skips().frames_outside_imu == 1);
    const auto events = t::stream_all(d);
    int64_t first_imu = -1;
    for (const auto& e : events)
      if (e.kind == crvios::dataset::Event::Kind::Imu && first_imu < 0) first_imu = e.imu.t_ns;
    CHECK(first_imu == t::kT0);
  }

  SUBCASE("camera stamps late by 2.5 ms with timeshift -2.5 ms give the frame times of the synchronized set") {
    for (int cam = 0; cam < 2; ++cam) {
      auto rows = t::read_lines(s.cam_csv(cam));
      for (size_t k = 1; k < rows.size(); ++k) {
        const size_t comma = rows[k].find(',');
        rows[k] = std::to_string(std::stoll(rows[k].substr(0, comma)) + kShift) + rows[k].substr(comma);
      }
      t::write_lines(s.cam_csv(cam), rows);
    }
    const t::KalibrFiles f = t::write_kalibr_from(s.root, kalibr_dir("shift_minus"), {-2.5e-3, -2.5e-3});
    const EurocDataset d = EurocDataset::open(s.root, kalibr_options(f));
    CHECK(d.frame_times_ns() == unshifted);
    CHECK(d.skips().frames_outside_imu == 0);
    // Without the shift, the same files put the frames 2.5 ms late.
    const EurocDataset raw = EurocDataset::open(s.root);
    CHECK(raw.frame_times_ns().front() == unshifted.front() + kShift);
  }

  SUBCASE("cam1's own shift differs: stereo frames take cam0's and the log says so") {
    const t::KalibrFiles f = t::write_kalibr_from(s.root, kalibr_dir("shift_differ"), {1e-3, 1.2e-3});
    const EurocDataset d = EurocDataset::open(s.root, kalibr_options(f));
    CHECK(d.frame_times_ns().front() == unshifted.front() + 1'000'000);
    CHECK(warned(d, "cam1.timeshift_cam_imu (1200000 ns) differs"));
  }

  SUBCASE("a shift beyond 1 s is a unit mistake") {
    const t::KalibrFiles f = t::write_kalibr_from(s.root, kalibr_dir("shift_unit"), {2.5, 2.5});
    const std::string e = open_error(s, f);
    CHECK(contains(e, f.camchain + ":" + std::to_string(line_of(f.camchain, "timeshift_cam_imu")) +
                          ": key 'cam0.timeshift_cam_imu'"));
    CHECK(contains(e, "wrong unit"));
  }
}

TEST_CASE("broken Kalibr files: the file, the line, the key path and what was expected") {
  const t::TestSet s = t::make_test_set("kalibr_broken", 6);
  const t::KalibrFiles f = t::write_kalibr_from(s.root, kalibr_dir("broken"));
  const std::string& cc = f.camchain;

  SUBCASE("missing intrinsics") {
    const size_t cam1 = line_of(cc, "cam1:");
    auto lines = t::read_lines(cc);
    lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(line_of(cc, "intrinsics:", cam1) - 1));
    t::write_lines(cc, lines);
    // Named at the line of the key whose mapping lacks it.
    CHECK(contains(open_error(s, f), cc + ":" + std::to_string(cam1) +
                                         ": missing key 'cam1.intrinsics' (expected [fu, fv, cu, cv])"));
  }
  SUBCASE("a missing camera of a stereo profile") {
    auto lines = t::read_lines(cc);
    lines.resize(line_of(cc, "cam1:") - 1);
    t::write_lines(cc, lines);
    CHECK(contains(open_error(s, f), "missing key 'cam1' (expected the calibration of cam1 (the profile runs 2 cameras))"));
    // A mono run needs cam0 only.
    OpenOptions mono = kalibr_options(f);
    mono.cameras = 1;
    CHECK(EurocDataset::open(s.root, mono).calibration().cameras.size() == 1);
  }
  SUBCASE("T_cam_imu with 3 rows") {
    auto lines = t::read_lines(cc);
    const size_t at = line_of(cc, "T_cam_imu:");
    lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(at + 3));  // the [0, 0, 0, 1] row
    t::write_lines(cc, lines);
    CHECK(contains(open_error(s, f), cc + ":" + std::to_string(at + 1) +
                                         ": key 'cam0.T_cam_imu': expected a 4x4 matrix: 4 rows of 4 numbers, found 3 rows"));
  }
  SUBCASE("a row of T_cam_imu with 3 numbers") {
    const size_t at = line_of(cc, "T_cam_imu:");
    const std::string row = t::read_lines(cc).at(at);
    replace_text(cc, row, row.substr(0, row.rfind(", ")) + "]");
    CHECK(contains(open_error(s, f), cc + ":" + std::to_string(at + 1) +
                                         ": key 'cam0.T_cam_imu': expected 4 numbers in row 1 of 4, found 3 values"));
  }
  SUBCASE("a non-orthonormal rotation") {
    const size_t at = line_of(cc, "T_cam_imu:");
    const std::string row = t::read_lines(cc).at(at);
    replace_text(cc, row, "  - [1.5, 0, 0, 0.1]");
    const std::string e = open_error(s, f);
    CHECK(contains(e, cc + ":" + std::to_string(at + 1) + ": key 'cam0.T_cam_imu': the upper-left 3x3 block is not a rotation matrix"));
  }
  SUBCASE("an unknown camera model") {
    replace_text(cc, "camera_model: pinhole", "camera_model: omni");
    CHECK(contains(open_error(s, f), cc + ":" + std::to_string(line_of(cc, "camera_model")) +
                                         ": key 'cam0.camera_model': only 'pinhole' is supported, found 'omni'"));
  }
  SUBCASE("an unknown distortion model") {
    replace_text(cc, "distortion_model: radtan", "distortion_model: fov");
    CHECK(contains(open_error(s, f), cc + ":" + std::to_string(line_of(cc, "distortion_model")) +
                                         ": key 'cam0.distortion_model': expected radial-tangential (radtan), "
                                         "equidistant or none, found 'fov'"));
  }
  SUBCASE("equidistant with five coefficients") {
    replace_text(cc, "distortion_model: radtan", "distortion_model: equidistant");
    replace_text(cc, "distortion_coeffs: [", "distortion_coeffs: [0.5, ");
    CHECK(contains(open_error(s, f), cc + ":" + std::to_string(line_of(cc, "distortion_coeffs")) +
                                         ": key 'cam0.distortion_coeffs': expected [k1, k2, k3, k4], found 5 values"));
  }
  SUBCASE("a YAML syntax error") {
    replace_text(cc, "  intrinsics: [", "  intrinsics: [[");
    CHECK(contains(open_error(s, f), cc + ":"));
    CHECK(contains(open_error(s, f), "YAML syntax error"));
  }
  SUBCASE("imu.yaml without gyroscope_noise_density") {
    replace_text(f.imu, "gyroscope_noise_density", "gyroscope_noise_densty");
    CHECK(contains(open_error(s, f), f.imu + ": missing key 'gyroscope_noise_density' (expected rad/s/sqrt(Hz))"));
  }
  SUBCASE("imu.yaml with a negative random walk") {
    replace_text(f.imu, "accelerometer_random_walk: ", "accelerometer_random_walk: -");
    CHECK(contains(open_error(s, f), f.imu + ":" + std::to_string(line_of(f.imu, "accelerometer_random_walk")) +
                                         ": key 'accelerometer_random_walk': expected m/s^3/sqrt(Hz) >= 0"));
  }
  SUBCASE("no Kalibr imu.yaml and no imu0/sensor.yaml") {
    std::filesystem::remove(s.layout.imu_dir() + "/sensor.yaml");
    const std::string e = open_error(s, f, false);
    CHECK(contains(e, s.layout.imu_dir() + "/sensor.yaml: missing file: with the Kalibr camchain " + cc));
    CHECK(contains(e, "give Kalibr's imu.yaml"));
  }
  SUBCASE("a Kalibr imu.yaml without its camchain") {
    OpenOptions o;
    o.kalibr_imu = f.imu;
    CHECK(contains(t::input_error([&] { EurocDataset::open(s.root, o); }),
                   f.imu + ": a Kalibr imu.yaml is read only with the Kalibr camchain-imucam.yaml"));
  }
  SUBCASE("a camchain that does not exist") {
    OpenOptions o;
    o.kalibr_camchain = cc + ".missing";
    CHECK(contains(t::input_error([&] { EurocDataset::open(s.root, o); }), cc + ".missing: cannot open file"));
  }
}

TEST_CASE("IMU noise: Kalibr's imu.yaml flat or under imu0, else imu0/sensor.yaml") {
  const t::TestSet s = t::make_test_set("kalibr_imu", 6);
  const t::KalibrFiles f = t::write_kalibr_from(s.root, kalibr_dir("imu"));
  const Calibration reference = EurocDataset::open(s.root).calibration();

  SUBCASE("no --imu: from the dataset's imu0/sensor.yaml, and the log says so") {
    const EurocDataset d = EurocDataset::open(s.root, kalibr_options(f, false));
    t::check_same_calibration(d.calibration(), reference, 1e-9);
    CHECK(warned(d, "IMU noise model and rate from"));
  }
  SUBCASE("under imu0, as Kalibr's results file has it") {
    auto lines = t::read_lines(f.imu);
    for (std::string& l : lines) l = "  " + l;
    lines.insert(lines.begin(), "imu0:");
    t::write_lines(f.imu, lines);
    const auto imu = crvios::dataset::read_kalibr_imu(f.imu);
    CHECK(imu.gyro_noise_density == reference.imu.gyro_noise_density);
    CHECK(imu.accel_random_walk == reference.imu.accel_random_walk);
    CHECK(imu.rate_hz == reference.imu.rate_hz);
    replace_text(f.imu, "update_rate", "update_rte");
    CHECK(contains(t::input_error([&] { crvios::dataset::read_kalibr_imu(f.imu); }),
                   f.imu + ":1: missing key 'imu0.update_rate' (expected the IMU sample rate in Hz)"));
  }
}
