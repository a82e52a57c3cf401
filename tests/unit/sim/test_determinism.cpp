// Same options and seed -> the same bytes in every file, whatever the
// number of render threads; another seed -> other images.
#include <doctest/doctest.h>

#include "crvios/host/dataset/euroc.hpp"
#include "crvios/host/sim/simulator.hpp"
#include "sim_test_util.hpp"

#include <filesystem>
#include <map>

using namespace crvios::sim;
namespace fs = std::filesystem;

namespace {

std::map<std::string, std::string> files_of(const std::string& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) out[fs::relative(e.path(), root).string()] = test::read_bytes(e.path());
  return out;
}

SimOptions options(const std::string& out, uint64_t seed, int threads) {
  SimOptions o;
  o.out_dir = out;
  o.preset = Preset::Difficult;
  o.duration_s = 0.3;
  o.stationary_s = 0.1;
  o.seed = seed;
  o.threads = threads;
  o.effects.motion_blur = o.effects.exposure_changes = o.effects.sensor_noise = true;
  o.objects = 6;
  return o;
}

}  // namespace

TEST_CASE("two runs with the same seed write byte-identical sequences; another seed differs") {
  const std::string a = test::tmp_dir("det_a"), b = test::tmp_dir("det_b"), c = test::tmp_dir("det_c");
  {
    const SimOptions o = options(a, 11, 2);
    write_simulation(prepare_simulation(o), o);
  }
  {
    const SimOptions o = options(b, 11, 1);
    write_simulation(prepare_simulation(o), o);
  }
  const auto fa = files_of(a), fb = files_of(b);
  REQUIRE(fa.size() == fb.size());
  size_t pngs = 0;
  for (const auto& file : fa) {
    // Not a structured binding: doctest's CHECK_MESSAGE captures it in a
    // lambda, which C++17 allows only for variables.
    const std::string& name = file.first;
    REQUIRE(fb.count(name) == 1);
    CHECK_MESSAGE(file.second == fb.at(name), name);
    pngs += name.size() > 4 && name.substr(name.size() - 4) == ".png";
  }
  CHECK(pngs == 2 * 7);  // 0.3 s at 20 Hz = 7 frames, both cameras

  {
    const SimOptions o = options(c, 12, 2);
    write_simulation(prepare_simulation(o), o);
  }
  const auto fc = files_of(c);
  size_t differing = 0;
  for (const auto& [name, bytes] : fa)
    if (fc.count(name) && fc.at(name) != bytes && name.find(".png") != std::string::npos) ++differing;
  CHECK(differing == pngs);
}

TEST_CASE("the written folder reads back with the EuRoC reader without warnings") {
  const std::string a = test::tmp_dir("readback");
  SimOptions o = options(a, 5, 2);
  o.duration_s = 0.5;
  const SimSetup setup = prepare_simulation(o);
  const SimResult r = write_simulation(setup, o);
  auto ds = crvios::dataset::EurocDataset::open(a);
  CHECK(ds.frame_count() == r.frames);
  CHECK(ds.frame_count() == 11);
  CHECK(ds.imu_count_in_file() == r.imu_samples);
  CHECK(ds.imu_count_in_file() == 101);
  CHECK(ds.calibration().cameras.size() == 2);
  CHECK(ds.calibration().cameras[1].fx == doctest::Approx(setup.calibration.cameras[1].fx));
  REQUIRE(ds.groundtruth_path().has_value());
  crvios::dataset::Event e;
  size_t frames = 0;
  while (ds.next(e))
    if (e.kind == crvios::dataset::Event::Kind::Frame) {
      ++frames;
      REQUIRE(e.frame.images.size() == 2);
      CHECK(e.frame.images[0].cols == 752);
      CHECK(e.frame.images[0].rows == 480);
    }
  CHECK(frames == 11);
  CHECK(ds.warnings().empty());
}
