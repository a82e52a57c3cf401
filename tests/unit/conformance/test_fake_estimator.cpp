// The fake estimator the suite gives policies declares the whole canonical
// vocabulary of params.h, in its logging order, with consistent ranges.
#include <doctest/doctest.h>

#include <crvios/params.h>

#include <cmath>
#include <string>

#include "common.hpp"

using namespace crvios::conformance;

TEST_CASE("conformance fake estimator: every canonical id, in order, then one of its own") {
  const FakeEstimator e = canonical_estimator();
  const char* const ids[] = CRVIOS_CANONICAL_PARAM_IDS;
  REQUIRE(e.params.size() == CRVIOS_CANONICAL_PARAM_COUNT + 1);
  REQUIRE(e.values.size() == e.params.size());
  for (size_t i = 0; i < CRVIOS_CANONICAL_PARAM_COUNT; ++i) {
    CAPTURE(ids[i]);
    CHECK(std::string(e.params[i].id) == ids[i]);
    CHECK(e.find(ids[i]) == static_cast<int>(i));
  }
  CHECK(std::string(e.params.back().id) == "fake.own_threshold");
  for (size_t i = 0; i < e.params.size(); ++i) {
    const crvios_param_info& p = e.params[i];
    CAPTURE(p.id);
    CHECK(p.min_value <= p.default_value);
    CHECK(p.default_value <= p.max_value);
    CHECK(e.values[i] == p.default_value);
    if (p.type == CRVIOS_PARAM_INTEGER) CHECK(std::floor(p.default_value) == p.default_value);
  }
  // The policies adapt these two online; the fake must let them.
  CHECK(e.params[static_cast<size_t>(e.find(CRVIOS_PARAM_FRONTEND_MAX_FEATURES))].mutability == CRVIOS_PARAM_ONLINE);
  CHECK(e.params[static_cast<size_t>(e.find(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS))].mutability == CRVIOS_PARAM_ONLINE);
}

TEST_CASE("conformance reduced fake estimator: only backend.max_iterations") {
  const FakeEstimator e = reduced_estimator();
  REQUIRE(e.params.size() == 1);
  CHECK(e.find(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS) == 0);
  CHECK(e.find(CRVIOS_PARAM_FRONTEND_MAX_FEATURES) == -1);
}
