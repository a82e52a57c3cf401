// Timestamp association, closest pairs first (rpg's associate()).
#include "crvios/host/eval/association.hpp"

#include "crvios/host/error.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace crvios::eval {

std::vector<Match> associate(const Trajectory& gt, const Trajectory& est, double max_dt_s) {
  if (!(max_dt_s > 0) || !std::isfinite(max_dt_s))
    throw InputError("association tolerance must be a positive number of seconds, got " + std::to_string(max_dt_s));
  const int64_t max_dt_ns = static_cast<int64_t>(std::llround(max_dt_s * 1e9));
  struct Candidate {
    int64_t dt;
    size_t est, gt;
  };
  std::vector<Candidate> candidates;
  size_t first = 0;  // first gt pose not too early for the current estimate (times increase)
  for (size_t e = 0; e < est.size(); ++e) {
    const int64_t t = est[e].t_ns;
    while (first < gt.size() && gt[first].t_ns <= t - max_dt_ns) ++first;
    for (size_t g = first; g < gt.size() && gt[g].t_ns < t + max_dt_ns; ++g) {
      const int64_t dt = gt[g].t_ns > t ? gt[g].t_ns - t : t - gt[g].t_ns;
      candidates.push_back({dt, e, g});
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    return std::tie(a.dt, a.est, a.gt) < std::tie(b.dt, b.est, b.gt);
  });
  std::vector<char> est_used(est.size(), 0), gt_used(gt.size(), 0);
  std::vector<Match> matches;
  for (const auto& c : candidates) {
    if (est_used[c.est] || gt_used[c.gt]) continue;
    est_used[c.est] = gt_used[c.gt] = 1;
    matches.push_back({c.gt, c.est});
  }
  std::sort(matches.begin(), matches.end(), [](const Match& a, const Match& b) { return a.est < b.est; });
  return matches;
}

}  // namespace crvios::eval
