#include "crvios/core/json/nesting.hpp"

#include <cstdint>
#include <vector>

namespace crvios::core {

namespace {

// The pointer of a refused text names this many levels, then "/…": enough
// to say which section of a file went wrong, with a bounded length however
// deep the text is.
constexpr int kShownLevels = 8;
// Bytes of a key shown in the pointer; a longer one ends in "…".
constexpr size_t kShownKeyBytes = 32;

struct Level {
  bool object = false;
  bool expecting_key = false;  // object: the next string literal is a key
  size_t index = 0;            // array: elements before the current one
  std::string key;             // object: the current key, decoded and shortened
};

void append_utf8(std::string& out, uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

// The code unit of "\uXXXX" at raw[at] (the backslash), or -1.
long unicode_escape(std::string_view raw, size_t at) {
  if (at + 6 > raw.size() || raw[at + 1] != 'u') return -1;
  long value = 0;
  for (size_t k = at + 2; k < at + 6; ++k) {
    const char h = raw[k];
    const int digit = h >= '0' && h <= '9'   ? h - '0'
                      : h >= 'a' && h <= 'f' ? h - 'a' + 10
                      : h >= 'A' && h <= 'F' ? h - 'A' + 10
                                             : -1;
    if (digit < 0) return -1;
    value = value * 16 + digit;
  }
  return value;
}

// The key as the parser will hold it (escapes decoded), so that the pointer
// matches the profile checker's. Only the first bytes are decoded: a key of
// 100 MB costs no more than one of 40 bytes.
std::string decode_key(std::string_view raw) {
  std::string out;
  size_t k = 0;
  while (k < raw.size() && out.size() <= kShownKeyBytes) {
    if (raw[k] != '\\' || k + 1 >= raw.size()) {
      out += raw[k++];
      continue;
    }
    const char e = raw[k + 1];
    if (e == 'u') {
      long cp = unicode_escape(raw, k);
      if (cp < 0) {  // not an escape the parser takes: it will say so
        out += "\\u";
        k += 2;
        continue;
      }
      k += 6;
      if (cp >= 0xD800 && cp <= 0xDBFF) {
        const long low = unicode_escape(raw, k);
        if (low >= 0xDC00 && low <= 0xDFFF) {
          cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          k += 6;
        } else {
          cp = 0xFFFD;
        }
      } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
        cp = 0xFFFD;
      }
      append_utf8(out, static_cast<uint32_t>(cp));
      continue;
    }
    switch (e) {
      case 'b': out += '\b'; break;
      case 'f': out += '\f'; break;
      case 'n': out += '\n'; break;
      case 'r': out += '\r'; break;
      case 't': out += '\t'; break;
      default: out += e;  // \" \\ \/ (and invalid ones, which the parser reports)
    }
    k += 2;
  }
  if (out.size() > kShownKeyBytes) {
    size_t cut = kShownKeyBytes;
    // Not inside a UTF-8 sequence: back to the byte that starts one.
    while (cut > 0 && (static_cast<unsigned char>(out[cut]) & 0xC0) == 0x80) --cut;
    out.resize(cut);
    out += "…";
  }
  return out;
}

std::string pointer_of(const std::vector<Level>& levels, bool elided) {
  std::string pointer;
  for (const Level& level : levels)
    pointer += "/" + (level.object ? json_pointer_token(level.key) : std::to_string(level.index));
  if (elided) pointer += "/…";
  return pointer;
}

}  // namespace

std::string json_pointer_token(std::string_view key) {
  std::string token;
  for (char c : key) {
    if (c == '~')
      token += "~0";
    else if (c == '/')
      token += "~1";
    else
      token += c;
  }
  return token;
}

std::string JsonTooDeep::message() const {
  return "JSON nested deeper than " + std::to_string(limit) + " levels (line " + std::to_string(line) + ", column " +
         std::to_string(column) + ")";
}

std::string JsonTooDeep::str() const { return pointer + ": " + message(); }

std::optional<JsonTooDeep> find_json_too_deep(std::string_view text, int limit) {
  // Only the levels the pointer shows are kept; below them a count is all
  // the scan needs, so its memory does not grow with the depth.
  std::vector<Level> levels;
  int depth = 0;
  long line = 1;
  size_t line_start = 0;
  const size_t n = text.size();
  for (size_t i = 0; i < n; ++i) {
    const char c = text[i];
    switch (c) {
      case '"': {
        const size_t begin = i + 1;
        size_t j = begin;
        while (j < n && text[j] != '"') {
          if (text[j] == '\\' && j + 1 < n) ++j;  // an escaped quote does not end the string
          if (text[j] == '\n') {
            ++line;
            line_start = j + 1;
          }
          ++j;
        }
        if (depth >= 1 && depth <= kShownLevels && levels.back().object && levels.back().expecting_key) {
          levels.back().key = decode_key(text.substr(begin, j - begin));
          levels.back().expecting_key = false;
        }
        i = j;  // the closing quote, or the end of an unterminated string
        break;
      }
      case '[':
      case '{':
        if (++depth > limit) {
          JsonTooDeep e;
          e.pointer = pointer_of(levels, depth - 1 > kShownLevels);
          e.line = line;
          e.column = static_cast<long>(i - line_start) + 1;
          e.limit = limit;
          return e;
        }
        if (depth <= kShownLevels) levels.push_back(Level{c == '{', c == '{', 0, {}});
        break;
      case ']':
      case '}':
        // Unbalanced brackets are the parser's to report; the count just stays >= 0.
        if (depth > 0) {
          if (depth <= kShownLevels) levels.pop_back();
          --depth;
        }
        break;
      case ',':
        if (depth >= 1 && depth <= kShownLevels) {
          if (levels.back().object)
            levels.back().expecting_key = true;
          else
            ++levels.back().index;
        }
        break;
      case '\n':
        ++line;
        line_start = i + 1;
        break;
      default: break;
    }
  }
  return std::nullopt;
}

}  // namespace crvios::core
