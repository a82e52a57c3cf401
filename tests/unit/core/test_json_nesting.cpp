// The nesting check every JSON reader runs before nlohmann::json parses
// (whose recursion a deep text overflows).
#include <doctest/doctest.h>

#include <crvios/core/json/nesting.hpp>

#include <string>

using crvios::core::find_json_too_deep;
using crvios::core::kJsonMaxDepth;

namespace {

std::string repeat(const std::string& s, size_t n) {
  std::string out;
  out.reserve(s.size() * n);
  for (size_t i = 0; i < n; ++i) out += s;
  return out;
}

std::string nested_arrays(size_t n) { return repeat("[", n) + repeat("]", n); }

}  // namespace

TEST_CASE("json nesting: 64 levels pass, the 65th is refused at its bracket") {
  CHECK(kJsonMaxDepth == 64);
  CHECK_FALSE(find_json_too_deep(nested_arrays(64)));
  CHECK_FALSE(find_json_too_deep(repeat("{\"a\": ", 64) + "1" + repeat("}", 64)));
  const auto arrays = find_json_too_deep(nested_arrays(65));
  REQUIRE(arrays);
  CHECK(arrays->line == 1);
  CHECK(arrays->column == 65);
  CHECK(arrays->limit == 64);
  CHECK(arrays->pointer == "/0/0/0/0/0/0/0/0/…");
  CHECK(arrays->message() == "JSON nested deeper than 64 levels (line 1, column 65)");
  CHECK(arrays->str() == "/0/0/0/0/0/0/0/0/…: JSON nested deeper than 64 levels (line 1, column 65)");
  // Depth is what counts, not the number of containers: 64 levels side by side many times.
  CHECK_FALSE(find_json_too_deep("[" + repeat(nested_arrays(63) + ",", 1000) + "1]"));
}

TEST_CASE("json nesting: 10^5 and 10^6 levels of arrays or objects are refused, unbalanced or not") {
  for (const size_t n : {size_t{100000}, size_t{1000000}}) {
    const auto arrays = find_json_too_deep(nested_arrays(n));
    REQUIRE(arrays);
    CHECK(arrays->column == 65);
    const auto open_only = find_json_too_deep(repeat("[", n));
    REQUIRE(open_only);
    CHECK(open_only->str() == arrays->str());
    const auto objects = find_json_too_deep(repeat("{\"a\":", n));
    REQUIRE(objects);
    CHECK(objects->pointer == "/a/a/a/a/a/a/a/a/…");
    CHECK(objects->column == 64 * 5 + 1);
  }
}

TEST_CASE("json nesting: brackets inside strings do not count, escaped quotes do not end them") {
  CHECK_FALSE(find_json_too_deep("{\"description\": \"" + repeat("[{", 100000) + "\"}"));
  CHECK_FALSE(find_json_too_deep("[\"\\\"" + repeat("[", 100) + "\", \"\\\\\"]"));
  // After an escaped backslash the quote does end the string: the brackets after it count.
  const auto after = find_json_too_deep("[\"\\\\\", " + repeat("[", 64));
  REQUIRE(after);
  CHECK(after->pointer == "/1/0/0/0/0/0/0/0/…");
  // Closing brackets in excess (a syntax error, the parser's to report) do not lower the count below zero.
  CHECK_FALSE(find_json_too_deep(repeat("]", 100) + nested_arrays(64)));
  CHECK(find_json_too_deep(repeat("]", 100) + nested_arrays(65)));
}

TEST_CASE("json nesting: the pointer names keys and indices as RFC 6901 does, line and column of the bracket") {
  const std::string text = "{\"name\": \"x\",\n \"estimator\": {\"plugin\": \"p\", \"config\": {\"a/b~c\": [1, {\"k\": " +
                           repeat("[", 64);
  const auto deep = find_json_too_deep(text);
  REQUIRE(deep);
  // estimator, config, a/b~c, [1] of the array, k, then the arrays: 8 levels shown.
  CHECK(deep->pointer == "/estimator/config/a~1b~0c/1/k/0/0/0/…");
  CHECK(deep->line == 2);
  CHECK(deep->column == static_cast<long>(text.size() - text.rfind('\n') - 1 - (64 - 60)));
  // A shallower path is shown whole.
  const auto shallow = find_json_too_deep("{\"a\": [[{\"b\": [", 4);
  REQUIRE(shallow);
  CHECK(shallow->pointer == "/a/0/0/b");
  CHECK(shallow->limit == 4);
  CHECK(shallow->message() == "JSON nested deeper than 4 levels (line 1, column 15)");
  // Escapes in a key are decoded (\u00e9 is é, the pair is U+1F600); a long key is shortened.
  const auto escaped = find_json_too_deep("{\"\\u00e9\\\"\\ud83d\\ude00\": [", 1);
  REQUIRE(escaped);
  CHECK(escaped->pointer == "/\xc3\xa9\"\xf0\x9f\x98\x80");
  const auto long_key = find_json_too_deep("{\"" + std::string(1000, 'k') + "\": [", 1);
  REQUIRE(long_key);
  CHECK(long_key->pointer == "/" + std::string(32, 'k') + "…");
  // A value string is no key: the key stays the member's.
  const auto value = find_json_too_deep("{\"a\": \"v\", \"b\": [", 1);
  REQUIRE(value);
  CHECK(value->pointer == "/b");
}

TEST_CASE("json nesting: a shortened key is not cut inside a UTF-8 sequence") {
  // 31 ASCII bytes, then a 2-byte é straddling the 32-byte cut.
  const auto deep = find_json_too_deep("{\"" + std::string(31, 'k') + "\xc3\xa9tail\": [", 1);
  REQUIRE(deep);
  CHECK(deep->pointer == "/" + std::string(31, 'k') + "…");
}
