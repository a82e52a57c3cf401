// The nesting limit of every JSON text crvios reads (profiles, plugin and
// policy configs, region tables, run summaries, conformance reports).
//
// nlohmann::json parses and destroys documents recursively, one stack frame
// per level: some 100,000 nested arrays overflow the stack (SIGSEGV). The
// check here is a flat scan of the text, run before the parser, so a deep
// input is refused before any recursion starts.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace crvios::core {

/// Levels of [ and { a JSON text may nest: far above any file crvios reads
/// (the JSON files of the tree nest 9 at most; a region table inside a
/// profile's policy config, about 11), far below what overflows a stack.
constexpr int kJsonMaxDepth = 64;

/// Where a text first nests deeper than the limit.
struct JsonTooDeep {
  /// RFC 6901 pointer of the container that opens the level past the limit,
  /// e.g. "/estimator/config/a/a/…": the first levels, then "/…" when there
  /// are more (a pointer 64 levels deep says no more than its start).
  std::string pointer;
  long line = 0;    ///< of its opening bracket, from 1
  long column = 0;  ///< in bytes, from 1
  int limit = kJsonMaxDepth;

  /// "JSON nested deeper than 64 levels (line 1, column 70)"
  std::string message() const;
  /// "<pointer>: <message()>", for readers whose errors do not carry the
  /// pointer apart.
  std::string str() const;
};

/// A key as an RFC 6901 reference token: '~' as "~0", '/' as "~1".
std::string json_pointer_token(std::string_view key);

/// One linear pass over `text` that tracks string literals and their escapes
/// and counts the depth of [ and {, without checking the rest of the syntax
/// (the parser run afterwards does). A [ or { inside a string does not count.
/// nullopt when no container is more than `limit` levels deep.
std::optional<JsonTooDeep> find_json_too_deep(std::string_view text, int limit = kJsonMaxDepth);

}  // namespace crvios::core
