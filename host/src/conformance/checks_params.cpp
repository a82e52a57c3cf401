// Parameter checks, shared by both plugin kinds (params.h contract).
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <set>

#include "subject.hpp"

namespace crvios::conformance {

using plugin_host::status_name;

namespace {

bool is_integer(double v) { return std::isfinite(v) && std::floor(v) == v; }

std::string pid(const crvios_param_info& p) { return std::string(p.id, strnlen(p.id, sizeof p.id)); }

// A value in range different from `current` (if the range allows one).
double other_value(const crvios_param_info& p, double current) {
  double v = current == p.max_value ? p.min_value : p.max_value;
  if (p.type == CRVIOS_PARAM_INTEGER) v = v == p.max_value ? std::floor(v) : std::ceil(v);
  return v;
}

}  // namespace

Verdict check_params_descriptors(const PluginRef& ref, const Options&) {
  auto lib = load_library(ref.path);
  auto subject = make_subject(*lib, ref);
  Findings f;
  // Read descriptors raw, to see what the plugin writes.
  std::vector<crvios_param_info> infos = subject->params();
  std::set<std::string> ids;
  for (const crvios_param_info& p : infos) {
    const std::string id = pid(p);
    const std::string at = "parameter '" + id + "'";
    if (strnlen(p.id, sizeof p.id) == sizeof p.id || strnlen(p.name, sizeof p.name) == sizeof p.name ||
        strnlen(p.unit, sizeof p.unit) == sizeof p.unit)
      f.fail(at + ": a string field is not NUL-terminated");
    if (!id_charset_ok(id)) f.fail(at + ": id must match [a-z0-9_.-]+");
    if (!ids.insert(id).second) f.fail(at + ": id declared twice");
    if (p.name[0] == '\0') f.warn(at + ": empty name");
    if (p.type != CRVIOS_PARAM_REAL && p.type != CRVIOS_PARAM_INTEGER)
      f.fail(at + ": unknown type " + std::to_string(p.type));
    if (p.mutability != CRVIOS_PARAM_BEFORE_START && p.mutability != CRVIOS_PARAM_ONLINE)
      f.fail(at + ": unknown mutability " + std::to_string(p.mutability));
    if (!std::isfinite(p.min_value) || !std::isfinite(p.max_value) || !std::isfinite(p.default_value)) {
      f.fail(at + ": non-finite min/max/default");
      continue;
    }
    if (p.min_value > p.max_value) f.fail(at + ": min " + num(p.min_value) + " > max " + num(p.max_value));
    if (p.default_value < p.min_value || p.default_value > p.max_value)
      f.fail(at + ": default " + num(p.default_value) + " outside [" + num(p.min_value) + ", " +
             num(p.max_value) + "]");
    if (p.type == CRVIOS_PARAM_INTEGER &&
        (!is_integer(p.min_value) || !is_integer(p.max_value) || !is_integer(p.default_value)))
      f.fail(at + ": integer parameter with non-integer min/max/default");
  }
  const uint32_t count = static_cast<uint32_t>(infos.size());
  if (ref.kind == CRVIOS_KIND_ESTIMATOR) {
    auto e = make_estimator(*lib, ref.id);
    crvios_param_info beyond{};
    beyond.struct_size = sizeof beyond;
    if (e.raw()->param_info(e.raw(), e.raw()->param_count(e.raw()), &beyond) >= 0)
      f.fail("param_info(param_count) did not return an error");
    if (e.raw()->param_count(e.raw()) != count) f.fail("param_info failed for some index < param_count");
  } else {
    auto p = make_policy(*lib, ref.id);
    crvios_param_info beyond{};
    beyond.struct_size = sizeof beyond;
    if (p.raw()->param_info(p.raw(), p.raw()->param_count(p.raw()), &beyond) >= 0)
      f.fail("param_info(param_count) did not return an error");
    if (p.raw()->param_count(p.raw()) != count) f.fail("param_info failed for some index < param_count");
  }
  return f.verdict(std::to_string(count) + " parameter descriptor(s) consistent");
}

Verdict check_params_defaults(const PluginRef& ref, const Options&) {
  auto lib = load_library(ref.path);
  auto subject = make_subject(*lib, ref);
  Findings f;
  const auto infos = subject->params();
  for (const crvios_param_info& p : infos) {
    double v = std::numeric_limits<double>::quiet_NaN();
    const int32_t st = subject->get(p.id, &v);
    if (st != CRVIOS_OK) f.fail("get '" + pid(p) + "' returned " + status_name(st));
    else if (!(v == p.default_value))
      f.fail("get '" + pid(p) + "' = " + num(v) + ", declared default " + num(p.default_value));
  }
  if (infos.empty()) return {Outcome::Skip, "no parameters declared", nullptr};
  return f.verdict("all " + std::to_string(infos.size()) + " parameter(s) read back their default");
}

Verdict check_params_refusals(const PluginRef& ref, const Options&) {
  auto lib = load_library(ref.path);
  auto subject = make_subject(*lib, ref);
  Findings f;
  const auto infos = subject->params();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  size_t tried = 0;
  const auto refuse = [&](const std::string& id, double value, int32_t want, const std::string& what) {
    double before = nan, after = nan;
    const bool known = subject->get(id.c_str(), &before) == CRVIOS_OK;
    const int32_t st = subject->set(id.c_str(), value);
    ++tried;
    f.expect_status("set " + what, st, want);
    if (known && (subject->get(id.c_str(), &after) != CRVIOS_OK || std::memcmp(&before, &after, sizeof before) != 0))
      f.fail("set " + what + " changed the stored value to " + num(after));
  };
  for (const crvios_param_info& p : infos) {
    const std::string id = pid(p);
    if (!std::isfinite(p.min_value) || !std::isfinite(p.max_value)) continue;
    const double span = std::max(1.0, std::abs(p.max_value - p.min_value));
    refuse(id, p.max_value + span, CRVIOS_ERR_OUT_OF_RANGE, describe(id, p.max_value + span) + " (above max)");
    refuse(id, p.min_value - span, CRVIOS_ERR_OUT_OF_RANGE, describe(id, p.min_value - span) + " (below min)");
    refuse(id, std::nextafter(p.max_value, inf), CRVIOS_ERR_OUT_OF_RANGE, id + " just above max");
    refuse(id, nan, CRVIOS_ERR_OUT_OF_RANGE, id + "=NaN");
    refuse(id, inf, CRVIOS_ERR_OUT_OF_RANGE, id + "=+Inf");
    refuse(id, -inf, CRVIOS_ERR_OUT_OF_RANGE, id + "=-Inf");
    if (p.type == CRVIOS_PARAM_INTEGER && p.max_value - p.min_value >= 1.0)
      refuse(id, p.min_value + 0.5, CRVIOS_ERR_OUT_OF_RANGE, describe(id, p.min_value + 0.5) + " (integer parameter)");
    // An accepted set, so that a plugin refusing everything does not pass.
    const int32_t ok = subject->set(p.id, p.default_value);
    f.expect_status("set " + describe(id, p.default_value) + " (its default)", ok, CRVIOS_OK);
  }
  refuse("no.such.parameter", 1.0, CRVIOS_ERR_UNKNOWN_ID, "of unknown id 'no.such.parameter'");
  refuse("", 1.0, CRVIOS_ERR_UNKNOWN_ID, "of empty id");
  if (!infos.empty()) {
    const std::string first = pid(infos.front());
    refuse(first + "X", infos.front().default_value, CRVIOS_ERR_UNKNOWN_ID, "of id '" + first + "X'");
    refuse(first + " ", infos.front().default_value, CRVIOS_ERR_UNKNOWN_ID, "of id '" + first + " '");
  }
  double dummy = 0;
  const int32_t unknown_get = subject->get("no.such.parameter", &dummy);
  f.expect_status("get of unknown id", unknown_get, CRVIOS_ERR_UNKNOWN_ID);
  return f.verdict(std::to_string(tried) + " bad sets refused with the documented status, values unchanged");
}

Verdict check_params_before_start(const PluginRef& ref, const Options&) {
  auto lib = load_library(ref.path);
  auto subject = make_subject(*lib, ref);
  Findings f;
  const auto infos = subject->params();
  // Before start every parameter may change.
  for (const crvios_param_info& p : infos) {
    const double v = other_value(p, p.default_value);
    f.expect_status("set " + describe(pid(p), v) + " before start", subject->set(p.id, v), CRVIOS_OK);
  }
  const int32_t st = subject->start();
  if (st < 0) return {Outcome::Fail, "start returned " + status_name(st), nullptr};
  size_t frozen = 0, online = 0;
  for (const crvios_param_info& p : infos) {
    double before = 0, after = 0;
    subject->get(p.id, &before);
    const double v = other_value(p, before);
    const int32_t s = subject->set(p.id, v);
    subject->get(p.id, &after);
    if (p.mutability == CRVIOS_PARAM_BEFORE_START) {
      ++frozen;
      f.expect_status("set " + describe(pid(p), v) + " (before-start) after start", s, CRVIOS_ERR_BAD_STATE);
      if (std::memcmp(&before, &after, sizeof before) != 0) f.fail("before-start '" + pid(p) + "' changed after start");
    } else {
      ++online;
      if (f.expect_status("set " + describe(pid(p), v) + " (online) after start", s, CRVIOS_OK) && after != v)
        f.fail("online '" + pid(p) + "' reads " + num(after) + " after set to " + num(v));
    }
  }
  if (infos.empty()) return {Outcome::Skip, "no parameters declared", nullptr};
  return f.verdict(std::to_string(frozen) + " before-start parameter(s) frozen by start, " + std::to_string(online) +
                   " online parameter(s) still settable");
}

Verdict check_params_online_streaming(const PluginRef& ref, const Options& options) {
  auto lib = load_library(ref.path);
  auto subject = make_subject(*lib, ref);
  Findings f;
  std::vector<crvios_param_info> online;
  for (const crvios_param_info& p : subject->params())
    if (p.mutability == CRVIOS_PARAM_ONLINE && std::isfinite(p.min_value) && std::isfinite(p.max_value) &&
        p.min_value <= p.max_value)
      online.push_back(p);
  if (online.empty()) return {Outcome::Skip, "no online parameters declared", nullptr};
  const int32_t st = subject->start();
  if (st < 0) return {Outcome::Fail, "start returned " + status_name(st), nullptr};
  std::mt19937_64 rng(options.seed ^ 0x5eedull);
  size_t sets = 0;
  subject->stream(options, f, [&](size_t) {
    const crvios_param_info& p = online[rng() % online.size()];
    double v = std::uniform_real_distribution<double>(p.min_value, p.max_value)(rng);
    if (p.type == CRVIOS_PARAM_INTEGER)
      v = std::min(std::floor(p.max_value), std::max(std::ceil(p.min_value), std::round(v)));
    ++sets;
    const int32_t s = subject->set(p.id, v);
    double back = 0;
    if (f.expect_status("set " + describe(pid(p), v) + " while streaming", s, CRVIOS_OK) &&
        (subject->get(p.id, &back) != CRVIOS_OK || back != v))
      f.fail("'" + pid(p) + "' reads " + num(back) + " after set to " + num(v));
  });
  return f.verdict(std::to_string(sets) + " random in-range sets of " + std::to_string(online.size()) +
                   " online parameter(s) accepted while data streamed (seed " + std::to_string(options.seed) + ")");
}

}  // namespace crvios::conformance
