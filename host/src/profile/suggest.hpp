// "Did you mean" hints for misspelled keys and ids.
#pragma once

#include <string>
#include <vector>

namespace crvios::profile::detail {

/// Optimal string alignment distance (Levenshtein plus adjacent
/// transpositions, so "parmas" is one edit from "params").
size_t edit_distance(const std::string& a, const std::string& b);

/// The closest candidate when it is close enough to be a likely typo
/// (distance <= max(1, size/3)), else "".
std::string closest(const std::string& word, const std::vector<std::string>& candidates);

/// " (did you mean 'x'?)" or "".
std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates);

/// "a, b, c".
std::string join(const std::vector<std::string>& items, const std::string& separator = ", ");

}  // namespace crvios::profile::detail
