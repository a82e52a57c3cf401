// Harnesses of the text readers: profiles, EuRoC CSV indexes, trajectories,
// sensor.yaml. Each goes through the reader's in-memory overload, which
// shares every line of parsing with the file version.
#include <sstream>
#include <string>

#include "crvios/host/error.hpp"
#include "crvios/host/eval/trajectory.hpp"
#include "crvios/host/profile/profile.hpp"
#include "dataset/euroc_index.hpp"
#include "dataset/sensor_yaml.hpp"
#include "harness.hpp"

namespace crvios::fuzz {

namespace {

std::string text_of(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace

int profile(const uint8_t* data, size_t size) {
  const std::string input = text_of(data, size);
  const size_t nul = input.find('\0');
  const std::string text = input.substr(0, nul);
  try {
    // A base folder that does not exist: resolving plugin_dirs must not
    // depend on what the machine holds.
    profile::Profile p = profile::parse_profile_text(text, "fuzz.json", "/nonexistent-crvios-fuzz");
    if (nul != std::string::npos) {
      std::istringstream sets(input.substr(nul + 1));
      std::string assignment;
      while (std::getline(sets, assignment)) {
        try {
          profile::apply_override(p, assignment);
        } catch (const InputError&) {
        }
      }
    }
    (void)p.resolved().dump();
  } catch (const InputError&) {
  }
  return 0;
}

int euroc_csv(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  std::istringstream in(text_of(data + 1, size - 1));
  try {
    if (data[0] % 2 == 0) {
      (void)dataset::detail::read_camera_csv(in, "mav0/cam0/data.csv");
    } else {
      std::vector<long> lines;
      (void)dataset::detail::read_imu_csv(in, "mav0/imu0/data.csv", &lines);
    }
  } catch (const InputError&) {
  }
  return 0;
}

int trajectory(const uint8_t* data, size_t size) {
  // The host reads with both settings of allow_equal_times.
  eval::ReadOptions options;
  options.allow_equal_times = size % 2 == 1;
  eval::ReadReport report;
  try {
    (void)eval::read_trajectory_text(text_of(data, size), "trajectory.txt", options, &report);
  } catch (const InputError&) {
  }
  return 0;
}

int sensor_yaml(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string text = text_of(data + 1, size - 1);
  try {
    if (data[0] % 2 == 0)
      (void)dataset::detail::parse_camera_yaml(text, "mav0/cam0/sensor.yaml", "cam0");
    else
      (void)dataset::detail::parse_imu_yaml(text, "mav0/imu0/sensor.yaml");
  } catch (const InputError&) {
  }
  return 0;
}

const std::vector<Harness>& harnesses() {
  static const std::vector<Harness> all = {
      {"profile", &profile},         {"euroc_csv", &euroc_csv},   {"trajectory", &trajectory},
      {"sensor_yaml", &sensor_yaml}, {"plugin_abi", &plugin_abi},
  };
  return all;
}

}  // namespace crvios::fuzz
