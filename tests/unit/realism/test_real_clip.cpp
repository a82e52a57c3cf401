// The realism statistics on the real V1_01_micro clip reproduce the values
// recorded in host/src/sim/README.md. Skips visibly when the shared data is
// absent.
#include <doctest/doctest.h>

#include "crvios/host/realism/compare.hpp"

#include <filesystem>

using namespace crvios::realism;

namespace {

const std::string kData = std::string(CRVIOS_SHARED_DATA_DIR) + "/euroc";

bool have_micro() {
  if (std::filesystem::is_directory(kData + "/V1_01_micro/mav0") &&
      std::filesystem::exists(kData + "/groundtruth/V1_01_easy.tum"))
    return true;
  MESSAGE("SKIPPED: " << kData << "/V1_01_micro or groundtruth/V1_01_easy.tum is absent; real-clip realism test not run");
  return false;
}

}  // namespace

TEST_CASE("V1_01_micro: image statistics and IMU residual bands as recorded in the sim README") {
  if (!have_micro()) return;
  Clip clip = load_clip(kData + "/V1_01_micro");
  clip.groundtruth = kData + "/groundtruth/V1_01_easy.tum";
  REQUIRE(clip.cam0.size() == 95);
  const ClipStats s = measure_clip(clip, StatOptions{});
  CHECK(s.fast_corners == doctest::Approx(885).epsilon(0.05));
  CHECK(s.grid_coverage == doctest::Approx(0.565).epsilon(0.05));
  CHECK(s.mean == doctest::Approx(145.6).epsilon(0.02));
  CHECK(s.noise == doctest::Approx(1.73).epsilon(0.05));
  REQUIRE(s.stereo_match.has_value());
  CHECK(*s.stereo_match == doctest::Approx(0.50).epsilon(0.1));
  REQUIRE(s.imu.has_value());
  CHECK(s.imu->gyro[2] == doctest::Approx(2.306e-3).epsilon(0.05));
  CHECK(s.imu->accel[2] == doctest::Approx(2.032).epsilon(0.05));
}
