// The CRVIOS profiles name region_init's tables fitted from sweeps of the
// estimators themselves (msckf-fitted-stand, vins-fitted-stand, okvis-fitted-stand;
// policies/README.md) and
// carry valid parameters for the two online policies.
#include <doctest/doctest.h>

#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "agility_dropper.hpp"
#include "delta_thresholds.hpp"
#include "harness.hpp"
#include "region_init.hpp"

namespace {

nlohmann::json profile(const std::string& name) {
  std::ifstream f(std::string(CRVIOS_POLICY_SOURCE_DIR) + "/../profiles/" + name);
  REQUIRE(f.good());
  return nlohmann::json::parse(f);
}

template <class P>
std::unique_ptr<P> from_section(const nlohmann::json& section) {
  nlohmann::json c = section.contains("config") ? section["config"] : nlohmann::json::object();
  // The logic is linked into this test, not loaded from the plugin library
  // that finds the installed tables beside itself: point it at the sources.
  if (c.contains("table")) c["table_dir"] = CRVIOS_POLICY_SOURCE_DIR "/region_init/tables";
  const std::string config = c.dump();
  auto p = std::make_unique<P>(test::config(config.c_str()));
  if (section.contains("params"))
    for (auto it = section["params"].begin(); it != section["params"].end(); ++it)
      REQUIRE_MESSAGE(p->set_param(it.key().c_str(), it.value().get<double>()) == CRVIOS_OK, it.key());
  return p;
}

/// The profile's three policies started in order on `e`; their start
/// decisions are left in `region_start`.
void start_chain(const std::string& name, const char* table, const test::Estimator& e, test::Decision& region_start) {
  const auto j = profile(name);
  REQUIRE(j["policies"].size() == 3);
  CHECK(j["policies"][0]["plugin"] == "region_init");
  CHECK(j["policies"][1]["plugin"] == "agility_dropper");
  CHECK(j["policies"][2]["plugin"] == "delta_thresholds");
  CHECK(j["policies"][0]["config"] == nlohmann::json{{"table", table}});  // by name, no inline copy
  auto region = from_section<crvios::policies::RegionInit>(j["policies"][0]);
  auto agility = from_section<crvios::policies::AgilityDropper>(j["policies"][1]);
  auto delta = from_section<crvios::policies::DeltaThresholds>(j["policies"][2]);
  test::Decision b, c;
  const crvios_policy_context ctx = e.context();
  REQUIRE(region->on_start(ctx, region_start.d) == CRVIOS_OK);
  REQUIRE(agility->on_start(ctx, b.d) == CRVIOS_OK);
  REQUIRE(delta->on_start(ctx, c.d) == CRVIOS_OK);
}

}  // namespace

TEST_CASE("CRVIOS profiles: region_init, agility_dropper, delta_thresholds in order; i3 initial values") {
  for (const char* name : {"msckf-crvios.json", "msckf-crvios-i3.json", "msckf-crvios-rpi4.json",
                           "msckf-crvios-stress.json"}) {
    CAPTURE(name);
    test::Estimator e;  // msckf, 2 x 1.7 GHz
    test::Decision a;
    start_chain(name, "msckf-fitted-stand", e, a);
    double phi = 0, rows = 0, cols = 0, lambda = 0;
    CHECK(a.has_change("frontend.max_features", &phi));
    CHECK(a.has_change("frontend.grid_rows", &rows));
    CHECK(a.has_change("frontend.grid_cols", &cols));
    CHECK(a.has_change("backend.max_iterations", &lambda));
    // msckf-fitted-stand's R2 choice, the same on every board of its sweep:
    // Phi 150 in total on a 3 x 4 grid, Lambda 3, W 10 (W is not declared by
    // this test estimator). msckf-fitted, fitted on the first realistic
    // renders, chose Phi 100; the paper-derived msckf table 173 on 4 x 5 and
    // Lambda 2 at 1.7 GHz.
    CHECK(phi == 150);
    CHECK(rows == 3);
    CHECK(cols == 4);
    CHECK(lambda == 3);
  }
  for (const char* name :
       {"vins-crvios.json", "vins-crvios-i3.json", "vins-crvios-rpi4.json", "vins-crvios-stress.json"}) {
    CAPTURE(name);
    test::Estimator e;  // 2 x 1.7 GHz
    e.id = "vins";
    // Defaults other than the table's outputs, so that each output shows up
    // as a change.
    e.params = {test::param("frontend.max_features", 20, 400, 200, true, true),
                test::param("backend.window_size", 4, 20, 12, true, false),
                test::param("backend.max_iterations", 1, 20, 10, true, false)};
    e.reset_values();
    test::Decision a;
    start_chain(name, "vins-fitted-stand", e, a);
    double phi = 0, window = 0, lambda = 0;
    CHECK(a.has_change("frontend.max_features", &phi));
    CHECK(a.has_change("backend.window_size", &window));
    CHECK(a.has_change("backend.max_iterations", &lambda));
    // vins-fitted-stand's R2 choice, the same on every board of its sweep:
    // the vins defaults (no cheaper setting came within 9 % of their
    // accuracy). vins-fitted, fitted before vins's IMU noise was measured,
    // chose Phi 60, W 6, Lambda 4; the paper's VINS-Mono table gives Phi 90,
    // W 8, Lambda 4 at 1.7 GHz.
    CHECK(phi == 150);
    CHECK(window == 10);
    CHECK(lambda == 8);
  }
  for (const char* name : {"msckf-baseline-i3.json", "msckf-baseline-rpi4.json", "msckf-baseline-stress.json",
                           "vins-baseline-i3.json", "vins-baseline-rpi4.json", "vins-baseline-stress.json"})
    CHECK(profile(name)["policies"].empty());
}

TEST_CASE("okvis CRVIOS profiles: region_init then agility_dropper, no delta_thresholds; i3 initial values") {
  for (const char* name : {"okvis-crvios-i3.json", "okvis-crvios-rpi4.json", "okvis-crvios-stress.json"}) {
    CAPTURE(name);
    const auto j = profile(name);
    // As the paper runs OKVIS: every parameter fixed at start, only frames
    // dropped online.
    REQUIRE(j["policies"].size() == 2);
    CHECK(j["policies"][0]["plugin"] == "region_init");
    CHECK(j["policies"][1]["plugin"] == "agility_dropper");
    CHECK(j["policies"][0]["config"] == nlohmann::json{{"table", "okvis-fitted-stand"}});
    test::Estimator e;  // 2 x 1.7 GHz
    e.id = "okvis";
    // Defaults other than the table's outputs, so that each output shows up
    // as a change.
    e.params = {test::param("frontend.max_features", 20, 400, 200, true, true),
                test::param("backend.keyframe_window", 2, 20, 7, true, false),
                test::param("backend.imu_window", 1, 20, 5, true, false),
                test::param("backend.max_iterations", 1, 20, 10, true, false)};
    e.reset_values();
    auto region = from_section<crvios::policies::RegionInit>(j["policies"][0]);
    auto agility = from_section<crvios::policies::AgilityDropper>(j["policies"][1]);
    test::Decision a, b;
    const crvios_policy_context ctx = e.context();
    REQUIRE(region->on_start(ctx, a.d) == CRVIOS_OK);
    REQUIRE(agility->on_start(ctx, b.d) == CRVIOS_OK);
    double phi = 0, keyframes = 0, imu_frames = 0, lambda = 0;
    CHECK(a.has_change("frontend.max_features", &phi));
    CHECK(a.has_change("backend.keyframe_window", &keyframes));
    CHECK(a.has_change("backend.imu_window", &imu_frames));
    CHECK(a.has_change("backend.max_iterations", &lambda));
    // okvis-fitted-stand's R2 choice, the same on every board of its sweep
    // and the same as okvis-fitted-ext's: Phi 150, W_kf 5, W_t 3, Lambda 3.
    CHECK(phi == 150);
    CHECK(keyframes == 5);
    CHECK(imu_frames == 3);
    CHECK(lambda == 3);
  }
  // The offline profiles carry the band fitted for okvis (okvis-band-fit.json):
  // the other estimators' 21/24 dropped 41 % of its frames.
  for (const char* name : {"okvis-crvios-i3.json", "okvis-crvios-rpi4.json"}) {
    CAPTURE(name);
    const auto params = profile(name)["policies"][1]["params"];
    CHECK(params["n_processed_min"] == 27);
    CHECK(params["n_processed_max"] == 30);
    CHECK(params["l_i"] == 40);
    CHECK(params["kappa_0_f"] == 0);
  }
  for (const char* name : {"okvis-baseline-i3.json", "okvis-baseline-rpi4.json", "okvis-baseline-stress.json"})
    CHECK(profile(name)["policies"].empty());
}
