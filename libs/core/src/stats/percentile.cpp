#include "crvios/core/stats/percentile.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace crvios::core {

double percentile(std::vector<double> values, double q) {
  if (values.empty() || std::isnan(q)) return std::numeric_limits<double>::quiet_NaN();
  const double clamped = std::clamp(q, 0.0, 1.0);
  const size_t last = values.size() - 1;
  const size_t rank = std::min(last, static_cast<size_t>(clamped * static_cast<double>(last) + 0.5));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(rank), values.end());
  return values[rank];
}

}  // namespace crvios::core
