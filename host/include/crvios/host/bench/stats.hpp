// Order statistics of the bench: per-run median / p95 of per-frame series,
// and the median over runs of those.
#pragma once

#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <vector>

namespace crvios::bench {

/// Named per-frame series of one run ("frame_ms", "frontend.pyramids" ...).
using Series = std::map<std::string, std::vector<double>>;

/// {"<name>": {"median": .., "p95": .., "frames": n}} for each series.
nlohmann::json summarize(const Series& series);

/// The median over runs of every statistic of the first run (runs: an array
/// of objects {"<name>": {"<statistic>": number}}); a run without a name or
/// statistic does not count for it.
nlohmann::json median_over_runs(const nlohmann::json& runs);

}  // namespace crvios::bench
