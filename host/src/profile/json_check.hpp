// Type and range checks of a JSON document that collect every problem with
// its JSON path (RFC 6901 pointer) instead of stopping at the first.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "crvios/host/profile/profile.hpp"

namespace crvios::profile::detail {

/// "/a/b" + key, with '~' and '/' escaped as the pointer syntax requires.
std::string child_path(const std::string& path, const std::string& key);
std::string child_path(const std::string& path, size_t index);

/// What a value is, for "found ..." messages: 'string "abc"', "number 3.5",
/// "an object", "an array", "null", "true".
std::string describe(const nlohmann::json& value);

class Checker {
 public:
  Checker(std::string file, std::vector<Issue>& issues) : file_(std::move(file)), issues_(issues) {}

  void error(const std::string& path, const std::string& message);
  const std::string& file() const { return file_; }

  /// Checks that `value` is an object whose keys are all in `allowed` and
  /// that every key of `required` is present. Unknown keys get a hint.
  bool object(const nlohmann::json& value, const std::string& path, const std::vector<std::string>& allowed,
              const std::vector<std::string>& required = {});

  /// Member `key` of object `parent` (path `path`) if present and of the
  /// right type; nullopt (and an issue when present but wrong) otherwise.
  std::optional<std::string> string(const nlohmann::json& parent, const std::string& path, const std::string& key);
  std::optional<double> number(const nlohmann::json& parent, const std::string& path, const std::string& key,
                               double min, double max, bool min_exclusive = false);
  std::optional<long long> integer(const nlohmann::json& parent, const std::string& path, const std::string& key,
                                   long long min, long long max);
  std::optional<bool> boolean(const nlohmann::json& parent, const std::string& path, const std::string& key);
  /// A string that must be one of `choices`.
  std::optional<std::string> choice(const nlohmann::json& parent, const std::string& path, const std::string& key,
                                    const std::vector<std::string>& choices);

 private:
  std::string file_;
  std::vector<Issue>& issues_;
};

/// Parses JSON text. On a syntax error or a number beyond a double adds one
/// issue "file:line:column" and returns nullopt; duplicate keys are issues too (the document is still
/// returned, the later value winning as in nlohmann::json). A text nested
/// deeper than core::kJsonMaxDepth is one issue at the JSON path where it
/// crosses the limit, found before parsing.
std::optional<nlohmann::json> parse_json_text(const std::string& text, const std::string& file,
                                              std::vector<Issue>& issues);

}  // namespace crvios::profile::detail
