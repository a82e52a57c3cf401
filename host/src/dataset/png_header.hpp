// The IHDR chunk of a PNG (size, bit depth, colour type), read without
// decoding the image, so that a whole sequence can be checked against the
// calibration and the estimators' pixel format at open time.
#pragma once

#include <optional>
#include <string>

namespace crvios::dataset::detail {

struct PngHeader {
  int width = 0;
  int height = 0;
  int bit_depth = 0;   ///< bits per channel: 1, 2, 4, 8 or 16
  int colour_type = 0; ///< 0 grey, 2 RGB, 3 palette, 4 grey + alpha, 6 RGBA
};

/// The PNG's header; nullopt when the file does not start like a PNG
/// (decoding will then decide whether it is readable).
std::optional<PngHeader> read_png_header(const std::string& path);

}  // namespace crvios::dataset::detail
