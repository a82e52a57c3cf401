#include "dataset/png_header.hpp"

#include <cstdint>
#include <cstring>
#include <fstream>

namespace crvios::dataset::detail {

std::optional<PngHeader> read_png_header(const std::string& path) {
  // 8-byte signature, then the IHDR chunk: length (4), "IHDR", width and
  // height as big-endian uint32, bit depth and colour type one byte each.
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  unsigned char b[26];
  std::ifstream in(path, std::ios::binary);
  if (!in.read(reinterpret_cast<char*>(b), sizeof b)) return std::nullopt;
  if (std::memcmp(b, kSignature, 8) != 0 || std::memcmp(b + 12, "IHDR", 4) != 0) return std::nullopt;
  auto be32 = [&](int at) {
    return (uint32_t{b[at]} << 24) | (uint32_t{b[at + 1]} << 16) | (uint32_t{b[at + 2]} << 8) | uint32_t{b[at + 3]};
  };
  const uint32_t w = be32(16), h = be32(20);
  if (w == 0 || h == 0 || w > 0x7fffffff || h > 0x7fffffff) return std::nullopt;
  return PngHeader{static_cast<int>(w), static_cast<int>(h), b[24], b[25]};
}

}  // namespace crvios::dataset::detail
