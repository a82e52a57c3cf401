// What the vins back-end and its initializer get from the front-end for one
// frame: the features seen in cam0, by track id.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>

namespace crvios::vins {

struct FeaturePoint {
  Eigen::Vector2d n;   ///< normalized undistorted (x, y) on the z = 1 plane of cam0
  Eigen::Vector2d uv;  ///< pixel in the original (distorted) cam0 image
};

/// Track id -> observation; ids are the front-end's (unique, never reused).
/// Ordered so that every loop over a frame's features is deterministic.
using FrameFeatures = std::map<uint64_t, FeaturePoint>;

}  // namespace crvios::vins
