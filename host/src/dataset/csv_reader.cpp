#include "dataset/csv_reader.hpp"

#include "crvios/host/error.hpp"

#include <charconv>
#include <cmath>

namespace crvios::dataset::detail {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::string quoted(std::string_view s) {
  constexpr size_t kMax = 40;
  std::string out = "'";
  out += s.size() > kMax ? std::string(s.substr(0, kMax)) + "..." : std::string(s);
  return out + "'";
}

}  // namespace

CsvReader::CsvReader(const std::string& path) : path_(path), file_(path), in_(&file_) {
  if (!file_) throw InputError::at(path, 0, "cannot open file for reading");
}

CsvReader::CsvReader(std::istream& in, const std::string& name) : path_(name), in_(&in) {}

bool CsvReader::next_row() {
  while (std::getline(*in_, text_)) {
    ++line_;
    const std::string_view row = trim(text_);
    if (row.empty() || row.front() == '#') continue;
    fields_.clear();
    size_t begin = 0;
    for (;;) {
      const size_t comma = row.find(',', begin);
      fields_.push_back(trim(row.substr(begin, comma == std::string_view::npos ? std::string_view::npos : comma - begin)));
      if (comma == std::string_view::npos) break;
      begin = comma + 1;
    }
    return true;
  }
  if (in_->bad()) fail("read error");
  return false;
}

void CsvReader::expect_fields(size_t n, const char* layout) const {
  if (fields_.size() != n)
    fail("expected " + std::to_string(n) + " comma-separated columns (" + layout + "), found " +
         std::to_string(fields_.size()));
}

int64_t CsvReader::timestamp_at(size_t k, const char* column) const {
  const std::string_view s = field(k);
  int64_t value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || value < 0)
    fail("column " + std::to_string(k + 1) + " (" + column + "): expected a non-negative integer, found " + quoted(s));
  return value;
}

double CsvReader::real_at(size_t k, const char* column) const {
  const std::string_view s = field(k);
  double value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size())
    fail("column " + std::to_string(k + 1) + " (" + column + "): expected a number, found " + quoted(s));
  if (!std::isfinite(value))
    fail("column " + std::to_string(k + 1) + " (" + column + "): expected a finite number, found " + quoted(s));
  return value;
}

void CsvReader::fail(const std::string& message) const { throw InputError::at(path_, line_, message); }

}  // namespace crvios::dataset::detail
