#pragma once
// Degrees for the error reports (evo reports rotation errors in degrees).
#include <cmath>

namespace crvios::eval::detail {

inline double rad2deg(double r) { return r * 180.0 / M_PI; }

}  // namespace crvios::eval::detail
