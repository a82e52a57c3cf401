// Machine-readable form of evaluation results (crvios eval --json, and the
// run summary).
#pragma once

#include "crvios/host/eval/ate.hpp"
#include "crvios/host/eval/relative_error.hpp"

#include <nlohmann/json.hpp>

#include <vector>

namespace crvios::eval {

nlohmann::json to_json(const ErrorStats& stats);
/// Scalar results and the transform; no per-pose arrays.
nlohmann::json to_json(const AteResult& ate);
nlohmann::json to_json(const RelativeErrorResult& re);
nlohmann::json to_json(const std::vector<RelativeErrorResult>& re);

/// Per-pose ATE errors, "t_s,trans_err_m,rot_err_deg" (crvios eval
/// --errors-out, crvios plot). Throws InputError when the file cannot be written.
void write_errors_csv(const std::string& path, const AteResult& ate);

}  // namespace crvios::eval
