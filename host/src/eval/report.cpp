// JSON form of evaluation results.
#include "crvios/host/eval/report.hpp"

#include "crvios/host/error.hpp"

#include <cstdio>
#include <fstream>

namespace crvios::eval {

void write_errors_csv(const std::string& path, const AteResult& ate) {
  std::ofstream out(path);
  if (!out) throw InputError::at(path, 0, "cannot create errors file");
  out << "# t_s,trans_err_m,rot_err_deg (alignment " << to_string(ate.alignment) << ")\n";
  char buf[96];
  for (size_t k = 0; k < ate.matched; ++k) {
    std::snprintf(buf, sizeof buf, "%s,%.9f,%.9f\n", format_tum_time(ate.t_ns[k]).c_str(), ate.trans_err_m[k],
                  ate.rot_err_deg[k]);
    out << buf;
  }
  if (!out) throw InputError::at(path, 0, "write failed");
}

nlohmann::json to_json(const ErrorStats& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"std", s.std},
          {"min", s.min},   {"max", s.max},   {"count", s.count}};
}

nlohmann::json to_json(const AteResult& a) {
  nlohmann::json R = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) R.push_back({a.transform.R(i, 0), a.transform.R(i, 1), a.transform.R(i, 2)});
  return {{"alignment", to_string(a.alignment)},
          {"matched", a.matched},
          {"trans_rmse_m", a.trans_rmse_m},
          {"trans_mean_m", a.trans_mean_m},
          {"trans_median_m", a.trans_median_m},
          {"trans_max_m", a.trans_max_m},
          {"rot_rmse_deg", a.rot_rmse_deg},
          {"rot_mean_deg", a.rot_mean_deg},
          {"rot_median_deg", a.rot_median_deg},
          {"rot_max_deg", a.rot_max_deg},
          {"scale", a.scale},
          {"transform", {{"s", a.transform.s}, {"R", R}, {"t", {a.transform.t.x(), a.transform.t.y(), a.transform.t.z()}}}}};
}

nlohmann::json to_json(const RelativeErrorResult& r) {
  nlohmann::json j = {{"length_m", r.length_m}, {"fraction", r.fraction}, {"count", r.count}};
  if (r.count > 0) {
    j["trans_m"] = to_json(r.trans_m);
    j["trans_pct"] = to_json(r.trans_pct);
    j["rot_deg"] = to_json(r.rot_deg);
    j["rot_deg_per_m"] = to_json(r.rot_deg_per_m);
    j["yaw_deg"] = to_json(r.yaw_deg);
  }
  return j;
}

nlohmann::json to_json(const std::vector<RelativeErrorResult>& re) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& r : re) j.push_back(to_json(r));
  return j;
}

}  // namespace crvios::eval
