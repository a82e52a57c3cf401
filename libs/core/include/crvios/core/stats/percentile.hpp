// The one percentile definition of crvios (reports, bench, tests), so that a
// "p95" means the same everywhere.
#pragma once

#include <vector>

namespace crvios::core {

/// Nearest rank on the sorted values: the element at index
/// round(q * (n - 1)), so q = 0 is the minimum, q = 1 the maximum and
/// q = 0.5 the middle element (the upper one of the two middles for an even
/// count). q is clamped to [0, 1]. NaN when values is empty or q is NaN.
double percentile(std::vector<double> values, double q);

}  // namespace crvios::core
