// The one percentile of the tree: nearest rank at round(q * (n - 1)).
#include <doctest/doctest.h>

#include <crvios/core/stats/percentile.hpp>

#include <cmath>
#include <limits>
#include <vector>

using crvios::core::percentile;

TEST_CASE("percentile: nearest rank on the sorted values, input order irrelevant") {
  const std::vector<double> v{7, 1, 9, 3, 5};  // sorted: 1 3 5 7 9
  CHECK(percentile(v, 0.0) == 1);
  CHECK(percentile(v, 1.0) == 9);
  CHECK(percentile(v, 0.5) == 5);
  CHECK(percentile(v, 0.25) == 3);   // index round(1.0) = 1
  CHECK(percentile(v, 0.3) == 3);    // index round(1.2) = 1
  CHECK(percentile(v, 0.375) == 5);  // index round(1.5) = 2: halves round up
  CHECK(percentile(v, 0.95) == 9);   // index round(3.8) = 4
}

TEST_CASE("percentile: even count takes the upper middle; one value is every percentile") {
  CHECK(percentile({4, 1, 3, 2}, 0.5) == 3);  // index round(1.5) = 2
  CHECK(percentile({42}, 0.0) == 42);
  CHECK(percentile({42}, 0.95) == 42);
}

TEST_CASE("percentile: q outside [0, 1] is clamped; empty input or NaN q gives NaN") {
  CHECK(percentile({1, 2, 3}, -0.5) == 1);
  CHECK(percentile({1, 2, 3}, 2.0) == 3);
  CHECK(std::isnan(percentile({}, 0.5)));
  CHECK(std::isnan(percentile({1, 2, 3}, std::numeric_limits<double>::quiet_NaN())));
}
