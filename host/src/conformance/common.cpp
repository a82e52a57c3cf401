#include "common.hpp"

#include <cctype>

#include <cmath>
#include <cstring>
#include <sstream>

#include "crvios/host/calibration.hpp"
#include "crvios/host/error.hpp"

namespace crvios::conformance {

using plugin_host::status_name;

namespace {
constexpr size_t kMaxMessages = 4;

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (size_t i = 0; i < items.size() && i < kMaxMessages; ++i) out += (i ? "; " : "") + items[i];
  if (items.size() > kMaxMessages) out += "; (" + std::to_string(items.size() - kMaxMessages) + " more)";
  return out;
}
}  // namespace

void Findings::fail(const std::string& what) { fails_.push_back(what); }
void Findings::warn(const std::string& what) { warns_.push_back(what); }

bool Findings::expect_status(const std::string& what, int32_t got, int32_t want) {
  if (got == want) return true;
  fail(what + " returned " + status_name(got) + ", expected " + status_name(want));
  return false;
}

bool Findings::expect_error(const std::string& what, int32_t got) {
  if (got < 0) return true;
  fail(what + " returned " + status_name(got) + ", expected an error status");
  return false;
}

Verdict Findings::verdict(const std::string& pass_message) const {
  if (!fails_.empty()) return {Outcome::Fail, join(fails_), nullptr};
  if (!warns_.empty()) return {Outcome::Warn, join(warns_), nullptr};
  return {Outcome::Pass, pass_message, nullptr};
}

std::shared_ptr<plugin_host::PluginLibrary> load_library(const std::string& path) {
  return plugin_host::PluginLibrary::open(path);
}

const crvios_calibration& suite_calibration() {
  static const crvios_calibration calibration = Calibration::euroc().to_abi();
  return calibration;
}

plugin_host::EstimatorInstance make_estimator(const plugin_host::PluginLibrary& lib, const std::string& id) {
  return lib.create_estimator(id, "{}", suite_calibration());
}

plugin_host::PolicyInstance make_policy(const plugin_host::PluginLibrary& lib, const std::string& id) {
  return lib.create_policy(id, "{}");
}

namespace {

crvios_param_info param(const char* id, const char* name, bool integer, bool online, double lo, double hi,
                        double def) {
  crvios_param_info p{};
  p.struct_size = sizeof p;
  p.type = integer ? CRVIOS_PARAM_INTEGER : CRVIOS_PARAM_REAL;
  p.mutability = online ? CRVIOS_PARAM_ONLINE : CRVIOS_PARAM_BEFORE_START;
  std::strncpy(p.id, id, sizeof p.id - 1);
  std::strncpy(p.name, name, sizeof p.name - 1);
  p.min_value = lo;
  p.max_value = hi;
  p.default_value = def;
  return p;
}

/// Plausible ranges of the fake estimator's canonical parameters, the
/// shape a real estimator gives them.
struct FakeRange {
  const char* id;
  const char* name;
  bool integer, online;
  double lo, hi, def;
};
constexpr FakeRange kCanonicalRanges[] = {
    {CRVIOS_PARAM_FRONTEND_MAX_FEATURES, "max features", true, true, 20, 400, 200},
    {CRVIOS_PARAM_FRONTEND_GRID_ROWS, "grid rows", true, false, 1, 12, 4},
    {CRVIOS_PARAM_FRONTEND_GRID_COLS, "grid cols", true, false, 1, 12, 5},
    {CRVIOS_PARAM_FRONTEND_IMAGE_SCALE, "image scale", false, false, 0.25, 1.0, 1.0},
    {CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, "max iterations", true, true, 1, 20, 10},
    {CRVIOS_PARAM_BACKEND_WINDOW_SIZE, "window size", true, false, 4, 40, 20},
    {CRVIOS_PARAM_BACKEND_KEYFRAME_WINDOW, "keyframe window", true, false, 2, 20, 5},
    {CRVIOS_PARAM_BACKEND_IMU_WINDOW, "imu window", true, false, 1, 10, 3},
    {CRVIOS_PARAM_BACKEND_SOLVE_INTERVAL, "solve interval", true, true, 1, 10, 1},
};
/// For a canonical id added to params.h without a range above: the fake
/// still declares it, so that policies meet the whole vocabulary.
constexpr FakeRange kOtherCanonical{nullptr, "canonical parameter", true, false, 1, 20, 5};

const FakeRange& canonical_range(const char* id) {
  for (const FakeRange& r : kCanonicalRanges)
    if (std::strcmp(r.id, id) == 0) return r;
  return kOtherCanonical;
}

}  // namespace

crvios_policy_context FakeEstimator::context() const {
  crvios_policy_context c{};
  c.struct_size = sizeof c;
  c.estimator_param_count = static_cast<uint32_t>(params.size());
  c.cpu = cpu;
  c.estimator_id = id.c_str();
  c.estimator_params = params.data();
  c.estimator_values = values.data();
  c.frame_rate_hz = 20.0;
  return c;
}

int FakeEstimator::find(const char* pid) const {
  for (size_t i = 0; i < params.size(); ++i)
    if (std::strncmp(params[i].id, pid, CRVIOS_ID_SIZE) == 0) return static_cast<int>(i);
  return -1;
}

FakeEstimator canonical_estimator() {
  FakeEstimator e;
  e.id = "conformance_fake_estimator";
  const char* const canonical_ids[] = CRVIOS_CANONICAL_PARAM_IDS;
  static_assert(sizeof canonical_ids / sizeof canonical_ids[0] == CRVIOS_CANONICAL_PARAM_COUNT,
                "CRVIOS_CANONICAL_PARAM_COUNT disagrees with CRVIOS_CANONICAL_PARAM_IDS");
  for (const char* id : canonical_ids) {
    const FakeRange& r = canonical_range(id);
    e.params.push_back(param(id, r.name, r.integer, r.online, r.lo, r.hi, r.def));
  }
  e.params.push_back(param("fake.own_threshold", "an estimator-specific parameter", false, true, 0.0, 1.0, 0.5));
  for (const auto& p : e.params) e.values.push_back(p.default_value);
  e.cpu = {sizeof(crvios_cpu_spec), 2, 1.7, 0.8};
  return e;
}

FakeEstimator reduced_estimator() {
  FakeEstimator e;
  e.id = "conformance_fake_estimator_reduced";
  e.params = {param(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, "max iterations", true, true, 2, 8, 5)};
  for (const auto& p : e.params) e.values.push_back(p.default_value);
  e.cpu = {sizeof(crvios_cpu_spec), 4, 1.5, 0.6};
  return e;
}

bool id_charset_ok(const std::string& id) {
  if (id.empty()) return false;
  for (const char c : id)
    if (!(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_' ||
          c == '.' || c == '-'))
      return false;
  return true;
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(15);
  s << v;
  return s.str();
}

std::string describe(const std::string& id, double value) {
  std::ostringstream s;
  s.precision(17);
  s << id << "=" << value;
  return s.str();
}

CheckResult run_check(const std::string& check_id, const PluginRef& ref, bool mandatory, const Options& options,
                      const std::function<Verdict()>& body) {
  CheckResult r;
  r.id = check_id;
  r.plugin = ref.id;
  r.mandatory = mandatory;
  const Verdict v = run_in_child(body, options.timeout_s, &r.seconds);
  r.outcome = v.outcome;
  r.message = v.message;
  return r;
}

}  // namespace crvios::conformance
