#include "crvios/host/bench/stats.hpp"

#include <crvios/core/stats/percentile.hpp>

#include <numeric>

namespace crvios::bench {

using core::percentile;
using nlohmann::json;

json summarize(const Series& series) {
  json out = json::object();
  for (const auto& [name, v] : series)
    out[name] = {{"median", percentile(v, 0.5)},
                 {"p95", percentile(v, 0.95)},
                 {"mean", v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size())},
                 {"frames", v.size()}};
  return out;
}

json median_over_runs(const json& runs) {
  json out = json::object();
  if (runs.empty()) return out;
  for (const auto& [name, stat] : runs[0].items())
    for (const auto& [key, first] : stat.items()) {
      (void)first;
      std::vector<double> v;
      for (const json& r : runs)
        if (r.contains(name) && r[name].contains(key) && r[name][key].is_number()) v.push_back(r[name][key].get<double>());
      out[name][key] = percentile(v, 0.5);
    }
  return out;
}

}  // namespace crvios::bench
