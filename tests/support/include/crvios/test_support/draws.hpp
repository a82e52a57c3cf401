#pragma once
/// Random vectors drawn in a fixed order.
///
/// C++ leaves the evaluation order of function arguments unspecified: GCC
/// evaluates `Eigen::Vector3d(n(rng), n(rng), n(rng))` last argument first,
/// clang first argument first, so the same seed gives each compiler other test
/// data. These draw the last component first, as GCC did, so the data the
/// tests' bounds were set on stay what they were, under either compiler.
#include <Eigen/Core>

namespace crvios::test_support {

template <class Distribution, class Rng>
Eigen::Vector2d draw2(Distribution& d, Rng& rng) {
  const double y = d(rng);
  const double x = d(rng);
  return {x, y};
}

template <class Distribution, class Rng>
Eigen::Vector3d draw3(Distribution& d, Rng& rng) {
  const double z = d(rng);
  const double y = d(rng);
  const double x = d(rng);
  return {x, y, z};
}

}  // namespace crvios::test_support
