// Line reader for the EuRoC CSV files: comment lines (#...) and blank lines
// are skipped, fields are split at commas and trimmed, and every parse error
// names file:line and the column.
#pragma once

#include <cstdint>
#include <fstream>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

namespace crvios::dataset::detail {

class CsvReader {
 public:
  /// Throws InputError when the file cannot be opened.
  explicit CsvReader(const std::string& path);
  /// Reads `in` (not owned, must outlive the reader); `name` stands for the
  /// file in messages.
  CsvReader(std::istream& in, const std::string& name);

  /// Advances to the next data row; false at the end of the file.
  bool next_row();

  long line() const { return line_; }
  const std::string& path() const { return path_; }
  size_t field_count() const { return fields_.size(); }
  std::string_view field(size_t k) const { return fields_.at(k); }

  /// Throws unless the row has exactly n fields; `layout` says which.
  void expect_fields(size_t n, const char* layout) const;
  /// Non-negative integer nanoseconds.
  int64_t timestamp_at(size_t k, const char* column) const;
  /// A finite real number.
  double real_at(size_t k, const char* column) const;

  [[noreturn]] void fail(const std::string& message) const;

 private:
  std::string path_;
  std::ifstream file_;
  std::istream* in_;
  std::string text_;
  std::vector<std::string_view> fields_;
  long line_ = 0;
};

}  // namespace crvios::dataset::detail
