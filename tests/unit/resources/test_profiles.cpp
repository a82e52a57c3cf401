// The resources sections of the CRVIOS profiles parse, and say what they
// claim (emulated board, mode, stress).
#include <doctest/doctest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "crvios/host/resources/settings.hpp"

using namespace crvios::resources;

namespace {
ResourceSettings resources_of(const std::string& name) {
  const std::string path = std::string(CRVIOS_SOURCE_DIR) + "/profiles/" + name;
  std::ifstream f(path);
  REQUIRE_MESSAGE(f.good(), path);
  const auto j = nlohmann::json::parse(f);
  return parse_resource_settings(j.at("resources"), path, "/resources");
}
}  // namespace

TEST_CASE("CRVIOS profiles: emulated boards and stress") {
  const auto i3 = resources_of("msckf-crvios-i3.json");
  CHECK(i3.mode == Mode::Virtual);
  CHECK(*i3.cpu.cores == 2);
  CHECK(*i3.cpu.freq_max_ghz == 1.7);
  const auto rpi = resources_of("msckf-crvios-rpi4.json");
  CHECK(*rpi.cpu.cores == 4);
  CHECK(*rpi.cpu.freq_max_ghz == 1.5);
  const auto stress = resources_of("msckf-crvios-stress.json");
  CHECK(stress.stress.enabled);
  CHECK(stress.stress.active_at(16.0));
  CHECK_FALSE(stress.stress.active_at(24.0));
  // The stress experiment loads the emulated board only, so it does not
  // depend on this machine's other load.
  CHECK(stress.stress.method == "emulated");
  CHECK(resources_of("msckf-crvios.json").mode == Mode::Proc);
  // Each baseline emulates the same board as its CRVIOS profile.
  CHECK(*resources_of("msckf-baseline-i3.json").cpu.freq_max_ghz == 1.7);
  CHECK(*resources_of("msckf-baseline-rpi4.json").cpu.cores == 4);
  CHECK(resources_of("msckf-baseline-stress.json").stress.period_s == stress.stress.period_s);
}
