#include "profile/json_check.hpp"

#include <cmath>
#include <set>
#include <sstream>

#include "crvios/core/json/nesting.hpp"
#include "profile/suggest.hpp"

namespace crvios::profile::detail {

using nlohmann::json;

std::string child_path(const std::string& path, const std::string& key) {
  return path + "/" + core::json_pointer_token(key);
}

std::string child_path(const std::string& path, size_t index) { return path + "/" + std::to_string(index); }

std::string describe(const json& value) {
  switch (value.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return value.get<bool>() ? "true" : "false";
    case json::value_t::string: {
      std::string s = value.get<std::string>();
      if (s.size() > 40) s = s.substr(0, 37) + "...";
      return "string \"" + s + "\"";
    }
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float: return "number " + value.dump();
    case json::value_t::object: return "an object";
    case json::value_t::array: return "an array";
    default: return "a " + std::string(value.type_name());
  }
}

void Checker::error(const std::string& path, const std::string& message) {
  issues_.push_back(Issue{file_, path.empty() ? "/" : path, message});
}

bool Checker::object(const json& value, const std::string& path, const std::vector<std::string>& allowed,
                     const std::vector<std::string>& required) {
  if (!value.is_object()) {
    error(path, "expected an object, found " + describe(value));
    return false;
  }
  for (const auto& [key, member] : value.items()) {
    bool known = false;
    for (const auto& a : allowed) known = known || a == key;
    if (!known)
      error(child_path(path, key), "unknown key '" + key + "'" + did_you_mean(key, allowed) +
                                       "; expected one of: " + join(allowed));
  }
  for (const auto& r : required)
    if (!value.contains(r)) error(child_path(path, r), "missing required key '" + r + "'");
  return true;
}

std::optional<std::string> Checker::string(const json& parent, const std::string& path, const std::string& key) {
  if (!parent.is_object() || !parent.contains(key)) return std::nullopt;
  const json& v = parent.at(key);
  if (!v.is_string()) {
    error(child_path(path, key), "expected a string, found " + describe(v));
    return std::nullopt;
  }
  return v.get<std::string>();
}

namespace {
std::string format_number(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}
}  // namespace

std::optional<double> Checker::number(const json& parent, const std::string& path, const std::string& key,
                                      double min, double max, bool min_exclusive) {
  if (!parent.is_object() || !parent.contains(key)) return std::nullopt;
  const json& v = parent.at(key);
  const std::string range = (min_exclusive ? "(" : "[") + format_number(min) + ", " + format_number(max) + "]";
  if (!v.is_number()) {
    error(child_path(path, key), "expected a number in " + range + ", found " + describe(v));
    return std::nullopt;
  }
  const double x = v.get<double>();
  if (!std::isfinite(x) || x > max || x < min || (min_exclusive && x == min)) {
    error(child_path(path, key), "expected a number in " + range + ", found " + describe(v));
    return std::nullopt;
  }
  return x;
}

std::optional<long long> Checker::integer(const json& parent, const std::string& path, const std::string& key,
                                          long long min, long long max) {
  if (!parent.is_object() || !parent.contains(key)) return std::nullopt;
  const json& v = parent.at(key);
  const std::string range = "[" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!v.is_number() || std::floor(v.get<double>()) != v.get<double>()) {
    error(child_path(path, key), "expected an integer in " + range + ", found " + describe(v));
    return std::nullopt;
  }
  const double x = v.get<double>();
  if (x < static_cast<double>(min) || x > static_cast<double>(max)) {
    error(child_path(path, key), "expected an integer in " + range + ", found " + describe(v));
    return std::nullopt;
  }
  return static_cast<long long>(x);
}

std::optional<bool> Checker::boolean(const json& parent, const std::string& path, const std::string& key) {
  if (!parent.is_object() || !parent.contains(key)) return std::nullopt;
  const json& v = parent.at(key);
  if (!v.is_boolean()) {
    error(child_path(path, key), "expected true or false, found " + describe(v));
    return std::nullopt;
  }
  return v.get<bool>();
}

std::optional<std::string> Checker::choice(const json& parent, const std::string& path, const std::string& key,
                                           const std::vector<std::string>& choices) {
  if (!parent.is_object() || !parent.contains(key)) return std::nullopt;
  const json& v = parent.at(key);
  std::vector<std::string> quoted;
  for (const auto& c : choices) quoted.push_back("\"" + c + "\"");
  if (!v.is_string()) {
    error(child_path(path, key), "expected one of " + join(quoted, " | ") + ", found " + describe(v));
    return std::nullopt;
  }
  const std::string s = v.get<std::string>();
  for (const auto& c : choices)
    if (c == s) return s;
  error(child_path(path, key),
        "expected one of " + join(quoted, " | ") + ", found " + describe(v) + did_you_mean(s, choices));
  return std::nullopt;
}

namespace {

// Where the parser is: one entry per open object/array, so that a duplicate
// key can be reported with its JSON path.
struct OpenContainer {
  bool is_object = true;
  std::string key;    // current key (objects)
  size_t index = 0;   // current element (arrays)
  std::set<std::string> seen;
};

// Where the container stack[levels] sits: the current members of the
// `levels` outer ones.
std::string path_of(const std::vector<OpenContainer>& stack, size_t levels) {
  std::string path;
  for (size_t i = 0; i < levels; ++i)
    path = stack[i].is_object ? child_path(path, stack[i].key) : child_path(path, stack[i].index);
  return path;
}

void line_column(const std::string& text, size_t byte, long& line, long& column) {
  line = 1;
  column = 1;
  const size_t end = std::min(byte > 0 ? byte - 1 : 0, text.size());
  for (size_t i = 0; i < end; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
}

}  // namespace

std::optional<json> parse_json_text(const std::string& text, const std::string& file, std::vector<Issue>& issues) {
  if (const auto deep = core::find_json_too_deep(text)) {
    issues.push_back(Issue{file, deep->pointer, deep->message()});
    return std::nullopt;
  }
  std::vector<OpenContainer> stack;
  std::vector<Issue> duplicates;
  json::parser_callback_t callback = [&](int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start: stack.push_back(OpenContainer{true, "", 0, {}}); break;
      case json::parse_event_t::array_start: stack.push_back(OpenContainer{false, "", 0, {}}); break;
      case json::parse_event_t::key: {
        if (stack.empty()) break;
        const std::string key = parsed.is_string() ? parsed.get<std::string>() : parsed.dump();
        // The path is built for a duplicate only. Built for every key, from a
        // copy of the open containers with the keys they had seen, it cost
        // each key time in the depth and in its ancestors' keys: quadratic
        // time for deeply nested objects or wide ones under wide ones.
        if (!stack.back().seen.insert(key).second)
          duplicates.push_back(
              Issue{file, child_path(path_of(stack, stack.size() - 1), key), "duplicate key '" + key + "'"});
        stack.back().key = key;
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!stack.empty()) stack.pop_back();
        if (!stack.empty() && !stack.back().is_object) ++stack.back().index;
        break;
      case json::parse_event_t::value:
        if (!stack.empty() && !stack.back().is_object) ++stack.back().index;
        break;
    }
    return true;
  };
  try {
    json j = json::parse(text, callback, /*allow_exceptions=*/true, /*ignore_comments=*/false);
    issues.insert(issues.end(), duplicates.begin(), duplicates.end());
    return j;
  } catch (const json::parse_error& e) {
    long line = 0, column = 0;
    line_column(text, e.byte, line, column);
    // nlohmann's text: "[json.exception.parse_error.101] parse error at line 3, column 5: <what>"
    std::string what = e.what();
    const size_t colon = what.find(": ", what.find("parse error"));
    if (colon != std::string::npos) what = what.substr(colon + 2);
    issues.push_back(Issue{file + ":" + std::to_string(line) + ":" + std::to_string(column), "",
                           "JSON syntax error: " + what});
    return std::nullopt;
  } catch (const json::out_of_range& e) {
    // A number beyond a double (1e400) is reported as out_of_range, which
    // carries no position: find the number the message quotes.
    std::string what = e.what();
    const size_t open = what.find('\'');
    const size_t close = open == std::string::npos ? open : what.find('\'', open + 1);
    std::string where = file;
    if (close != std::string::npos) {
      const size_t at = text.find(what.substr(open + 1, close - open - 1));
      if (at != std::string::npos) {
        long line = 0, column = 0;
        line_column(text, at + 1, line, column);
        where += ":" + std::to_string(line) + ":" + std::to_string(column);
      }
    }
    const size_t bracket = what.find("] ");
    if (bracket != std::string::npos) what = what.substr(bracket + 2);
    issues.push_back(Issue{where, "", "JSON number out of range: " + what + " (expected a number a double can hold)"});
    return std::nullopt;
  }
}

}  // namespace crvios::profile::detail
