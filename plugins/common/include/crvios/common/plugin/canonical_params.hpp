// Parameter specs for the canonical ids of params.h: the vocabulary fixes
// the id, its type and unit; each estimator chooses its range, default,
// mutability and, if it wants, a name that says what the value means for it.
#pragma once

#include <crvios/sdk/plugin.hpp>

#include <string>

namespace crvios::common::plugin {

struct CanonicalBounds {
  double min_value;
  double max_value;
  double default_value;
  bool online;              ///< false: before start only
  std::string name = "";    ///< "" = the vocabulary's name
};

/// The spec of canonical parameter `id` with these bounds. Throws
/// std::logic_error for an id that is not canonical (a plugin bug).
sdk::ParamSpec canonical_spec(const char* id, const CanonicalBounds& bounds);

/// The shared front-end's FAST threshold: not canonical, but every estimator
/// built on StereoTracker declares it under this id.
inline constexpr const char* kFastThresholdId = "frontend.fast_threshold";

}  // namespace crvios::common::plugin
