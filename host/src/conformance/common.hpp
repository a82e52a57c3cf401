// Shared pieces of the conformance checks (internal to the suite).
#pragma once

#include <crvios/crvios.h>

#include <memory>
#include <string>
#include <vector>

#include "child.hpp"
#include "crvios/host/conformance/suite.hpp"
#include "crvios/host/plugin_host/plugin_host.hpp"

namespace crvios::conformance {

/// What one check is run on.
struct PluginRef {
  std::string path;
  std::string id;  ///< empty for library-level checks
  uint32_t kind = 0;
};

/// Collects problems of one check; the verdict is Fail if any fail was
/// recorded, else Warn if any warning, else Pass.
class Findings {
 public:
  void fail(const std::string& what);
  void warn(const std::string& what);
  bool failed() const { return !fails_.empty(); }
  /// Expects `got` == `want` for the call `what`; records a fail otherwise.
  bool expect_status(const std::string& what, int32_t got, int32_t want);
  /// Expects a negative status (any error).
  bool expect_error(const std::string& what, int32_t got);
  Verdict verdict(const std::string& pass_message) const;

 private:
  std::vector<std::string> fails_, warns_;
};

std::shared_ptr<plugin_host::PluginLibrary> load_library(const std::string& path);
/// The EuRoC calibration given to estimators by the suite.
const crvios_calibration& suite_calibration();
plugin_host::EstimatorInstance make_estimator(const plugin_host::PluginLibrary& lib, const std::string& id);
plugin_host::PolicyInstance make_policy(const plugin_host::PluginLibrary& lib, const std::string& id);

/// A fake estimator parameter table for policies: every canonical id of
/// params.h with plausible ranges (full), or a reduced set.
struct FakeEstimator {
  std::string id;
  std::vector<crvios_param_info> params;
  std::vector<double> values;
  crvios_cpu_spec cpu{};
  crvios_policy_context context() const;
  /// Index of id, -1 when not declared.
  int find(const char* id) const;
};
FakeEstimator canonical_estimator();
FakeEstimator reduced_estimator();

/// Plugin and parameter ids: non-empty, [a-z0-9_.-] only.
bool id_charset_ok(const std::string& id);

/// A number as text, shortest form that reads back ("1000", "0.25").
std::string num(double v);
/// "frontend.max_features" etc. with a value, as text.
std::string describe(const std::string& id, double value);

/// Runs a check body in a child with the suite's timeout.
CheckResult run_check(const std::string& check_id, const PluginRef& ref, bool mandatory, const Options& options,
                      const std::function<Verdict()>& body);

// Check bodies (each runs inside a child process).
Verdict check_library_load(const PluginRef& ref, const Options& options);
Verdict check_library_negotiation(const PluginRef& ref, const Options& options);
Verdict check_library_descriptors(const PluginRef& ref, const Options& options);
Verdict check_library_cycles(const PluginRef& ref, const Options& options);
Verdict check_create_refusals(const PluginRef& ref, const Options& options);
Verdict check_create_null_id(const PluginRef& ref, const Options& options);
Verdict check_params_descriptors(const PluginRef& ref, const Options& options);
Verdict check_params_defaults(const PluginRef& ref, const Options& options);
Verdict check_params_refusals(const PluginRef& ref, const Options& options);
Verdict check_params_before_start(const PluginRef& ref, const Options& options);
Verdict check_params_online_streaming(const PluginRef& ref, const Options& options);
Verdict check_estimator_lifecycle(const PluginRef& ref, const Options& options);
Verdict check_estimator_replay(const PluginRef& ref, const Options& options);
Verdict check_estimator_produces_state(const PluginRef& ref, const Options& options);
/// crvios.warm_start/1: bad states refused, the first pose at the given one.
Verdict check_estimator_warm_start(const PluginRef& ref, const Options& options);
Verdict check_estimator_pose_first(const PluginRef& ref, const Options& options);
/// kind: imu_out_of_order, frame_out_of_order, wrong_image_size,
/// unknown_pixel_format, nan_imu, null_pointers.
Verdict check_estimator_bad_input(const PluginRef& ref, const Options& options, const std::string& kind);
Verdict check_policy_lifecycle(const PluginRef& ref, const Options& options);
Verdict check_policy_determinism(const PluginRef& ref, const Options& options);
Verdict check_policy_requested_params(const PluginRef& ref, const Options& options);
Verdict check_policy_context_sizes(const PluginRef& ref, const Options& options);
Verdict check_policy_bad_inputs(const PluginRef& ref, const Options& options);
Verdict check_policy_initializing_drop(const PluginRef& ref, const Options& options);

}  // namespace crvios::conformance
