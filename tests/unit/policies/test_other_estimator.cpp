// The three policies address an estimator only through the canonical
// parameter ids it declares, so a different estimator plugin (another id,
// other ranges and defaults, extra parameters of its own) is adapted by the
// same policies with no change to them.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>

#include "agility_dropper.hpp"
#include "delta_thresholds.hpp"
#include "harness.hpp"
#include "region_init.hpp"

namespace {

constexpr int64_t kFrameNs = 50000000;
constexpr int64_t kImuNs = 5000000;

/// A VIO backend that is not msckf: its own id, a wider feature range with
/// another default, iterations capped at 8, and a parameter of its own.
test::Estimator other_vio() {
  test::Estimator e;
  e.id = "other_vio";
  e.params = {test::param(CRVIOS_PARAM_FRONTEND_MAX_FEATURES, 30, 1000, 300, true, true),
              test::param(CRVIOS_PARAM_FRONTEND_GRID_ROWS, 1, 8, 3, true, false),
              test::param(CRVIOS_PARAM_FRONTEND_GRID_COLS, 1, 8, 3, true, false),
              test::param(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, 1, 8, 8, true, true),
              test::param("other.keyframe_parallax_px", 1, 50, 10, false, true)};
  e.reset_values();
  return e;
}

std::string msckf_table_for(const std::string& estimator_table) {
  std::ifstream f(CRVIOS_POLICY_SOURCE_DIR "/region_init/tables/msckf-paper.json");
  REQUIRE(f.good());
  nlohmann::json c;
  c["tables"]["msckf"] = nlohmann::json::parse(f);
  c["table"] = estimator_table;
  return c.dump();
}

}  // namespace

TEST_CASE("another estimator with the canonical ids: initialized, dropped and adapted by the same policies") {
  test::Estimator e = other_vio();

  // region_init: a table is chosen by name (the estimator's id has none);
  // the values land within this estimator's declared bounds.
  crvios::policies::RegionInit region(test::config(msckf_table_for("msckf").c_str()));
  test::Decision initial;
  const crvios_policy_context ctx = e.context();
  REQUIRE(region.on_start(ctx, initial.d) == CRVIOS_OK);
  double rows = 0, cols = 0, phi = 0, lambda = 0;
  REQUIRE(initial.has_change(CRVIOS_PARAM_FRONTEND_GRID_ROWS, &rows));
  REQUIRE(initial.has_change(CRVIOS_PARAM_FRONTEND_GRID_COLS, &cols));
  REQUIRE(initial.has_change(CRVIOS_PARAM_FRONTEND_MAX_FEATURES, &phi));
  REQUIRE(initial.has_change(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, &lambda));
  CHECK(rows == 4);  // i3-4010U, R2: 3.75 -> 4, 4.75 -> 5, as for msckf
  CHECK(cols == 5);
  CHECK(phi == 92);  // the paper's S-MSCKF Phi: 4.61 per cell x 20 cells
  CHECK(lambda == 3);
  CHECK_FALSE(initial.has_change("other.keyframe_parallax_px"));
  for (uint32_t i = 0; i < initial.d.change_count; ++i) e.value(initial.changes[i].id) = initial.changes[i].value;

  // Without a table of its name and none chosen, start fails saying so.
  {
    nlohmann::json c = nlohmann::json::parse(msckf_table_for("msckf"));
    c.erase("table");
    crvios::policies::RegionInit unnamed(test::config(c.dump().c_str()));
    test::Decision d;
    CHECK(unnamed.on_start(ctx, d.d) != CRVIOS_OK);
  }

  // delta_thresholds: chi 30 % over chi_T reduces this estimator's Phi and
  // Lambda within its bounds, then restores them to the region_init values.
  crvios::policies::DeltaThresholds delta(test::config("{}"));
  REQUIRE(delta.set_param("chi_threshold", 60) == CRVIOS_OK);
  REQUIRE(delta.set_param("delta_0", 50) == CRVIOS_OK);  // no drops here
  REQUIRE(delta.set_param("kappa_0_p", 2) == CRVIOS_OK);
  test::LogicPolicy delta_link(delta, "delta_thresholds");
  test::Host host(e, {&delta_link});
  host.start(e);
  host.chain.add_resource(test::chi_sample(0, 90));
  double min_phi = phi, min_lambda = lambda;
  for (int k = 0; k < 40; ++k) {
    const auto d = host.step(k * kFrameNs);
    REQUIRE(d.answers[0].status == CRVIOS_OK);
    CHECK_FALSE(d.drop);
    CHECK_FALSE(test::has_change(d.answers[0].decision, "other.keyframe_parallax_px"));
    min_phi = std::min(min_phi, e.value("frontend.max_features"));
    min_lambda = std::min(min_lambda, e.value("backend.max_iterations"));
  }
  // The floor is max(min_fraction x initial = 27.6, this estimator's declared minimum 30).
  CHECK(min_phi == 30);
  CHECK(min_lambda == 1);
  host.chain.add_resource(test::chi_sample(2 * 1000000000LL, 10));
  for (int k = 40; k < 80; ++k) REQUIRE(host.step(k * kFrameNs).answers[0].status == CRVIOS_OK);
  CHECK(e.value("frontend.max_features") == phi);
  CHECK(e.value("backend.max_iterations") == lambda);
  CHECK(e.value("other.keyframe_parallax_px") == 10);

  // agility_dropper: gentle motion drops frames of this estimator too.
  crvios::policies::AgilityDropper agility(test::config("{}"));
  REQUIRE(agility.set_param("kappa_0_f", 0) == CRVIOS_OK);
  test::LogicPolicy agility_link(agility, "agility_dropper");
  test::Host h2(e, {&agility_link});
  h2.start(e);
  int dropped = 0;
  for (int k = 0; k < 400; ++k) {
    for (int i = 0; i < 10; ++i) h2.chain.add_imu(test::imu(k * kFrameNs + i * kImuNs, 0, 0, 0.01, 0, 0, 9.81));
    const auto d = h2.step(k * kFrameNs);
    REQUIRE(d.answers[0].status == CRVIOS_OK);
    dropped += d.drop ? 1 : 0;
  }
  CHECK(h2.chain.stats().policy_errors == 0);
  CHECK(dropped > 100);
}
