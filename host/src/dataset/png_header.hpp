// Size of a PNG from its IHDR chunk, without decoding the image, so that a
// whole sequence can be checked against the calibration at open time.
#pragma once

#include <optional>
#include <string>

namespace crvios::dataset::detail {

struct PngSize {
  int width = 0;
  int height = 0;
};

/// The size in the PNG header; nullopt when the file does not start like a
/// PNG (decoding will then decide whether it is readable).
std::optional<PngSize> read_png_size(const std::string& path);

}  // namespace crvios::dataset::detail
