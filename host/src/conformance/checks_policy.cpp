// Policy checks: lifecycle, determinism, requested parameters, bad inputs.
#include <cmath>
#include <limits>

#include "subject.hpp"

namespace crvios::conformance {

using plugin_host::status_name;

namespace {

crvios_imu_sample rest_sample() {
  crvios_imu_sample s{};
  s.struct_size = sizeof s;
  s.t_ns = 1403715273262142976LL;
  s.accel_i[2] = 9.81;
  return s;
}

crvios_frame_context frame_context(const FakeEstimator& est) {
  crvios_frame_context fc{};
  fc.struct_size = sizeof fc;
  fc.estimator_status = CRVIOS_TRACKING_OK;
  fc.t_ns = 1403715273262142976LL;
  fc.estimator_param_count = static_cast<uint32_t>(est.values.size());
  fc.estimator_values = est.values.data();
  fc.last_frame_cpu_ns = -1;
  return fc;
}

}  // namespace

Verdict check_policy_lifecycle(const PluginRef& ref, const Options&) {
  auto lib = load_library(ref.path);
  auto p = make_policy(*lib, ref.id);
  const crvios_policy* raw = p.raw();
  Findings f;
  const FakeEstimator est = canonical_estimator();
  const crvios_imu_sample imu = rest_sample();
  crvios_resource_sample res{sizeof(crvios_resource_sample), 0, imu.t_ns, 50.0, 40.0};
  const crvios_frame_context fc = frame_context(est);
  plugin_host::Decision d;
  f.expect_status("add_imu before start", p.add_imu(imu), CRVIOS_ERR_BAD_STATE);
  if (p.last_error().empty()) f.warn("last_error is empty after a refused call");
  f.expect_status("add_resource before start", p.add_resource(res), CRVIOS_ERR_BAD_STATE);
  f.expect_status("decide before start", p.decide(fc, d), CRVIOS_ERR_BAD_STATE);
  crvios_frame_outcome o{sizeof(crvios_frame_outcome), 1, fc.t_ns, 0, 0, 0};
  f.expect_status("frame_done before start", p.frame_done(o), CRVIOS_ERR_BAD_STATE);
  crvios_decision initial{};
  initial.struct_size = sizeof initial;
  f.expect_error("start(NULL context)", raw->start(raw, nullptr, &initial));
  const crvios_policy_context c = est.context();
  f.expect_error("start(context, NULL decision)", raw->start(raw, &c, nullptr));
  plugin_host::Decision first;
  f.expect_status("start", p.start(c, first), CRVIOS_OK);
  f.expect_status("second start", p.start(c, first), CRVIOS_ERR_BAD_STATE);
  f.expect_error("decide(NULL frame)", raw->decide(raw, nullptr, &initial));
  f.expect_error("decide(frame, NULL decision)", raw->decide(raw, &fc, nullptr));
  f.expect_error("frame_done(NULL)", raw->frame_done(raw, nullptr));
  f.expect_error("add_imu(NULL)", raw->add_imu(raw, nullptr));
  f.expect_error("add_resource(NULL)", raw->add_resource(raw, nullptr));
  f.expect_status("decide after start", p.decide(fc, d), CRVIOS_OK);
  f.expect_status("frame_done after decide", p.frame_done(o), CRVIOS_OK);
  return f.verdict("calls before start refused with BAD_STATE, NULL arguments refused, start once");
}

Verdict check_policy_determinism(const PluginRef& ref, const Options& options) {
  auto lib = load_library(ref.path);
  Findings f;
  auto a = make_policy(*lib, ref.id);
  auto b = make_policy(*lib, ref.id);
  const DriveResult ra = drive_policy(a, canonical_estimator(), options, f, false);
  const DriveResult rb = drive_policy(b, canonical_estimator(), options, f, false);
  if (ra.log.size() != rb.log.size()) {
    f.fail("the two runs made " + std::to_string(ra.log.size()) + " and " + std::to_string(rb.log.size()) +
           " decisions");
  } else {
    for (size_t i = 0; i < ra.log.size(); ++i)
      if (ra.log[i] != rb.log[i]) {
        f.fail("decision " + std::to_string(i) + " differs: '" + ra.log[i] + "' vs '" + rb.log[i] + "'");
        break;
      }
  }
  return f.verdict(std::to_string(ra.log.size()) + " decisions identical in two fresh instances (" +
                   std::to_string(ra.dropped) + " drops, " + std::to_string(ra.changes) + " parameter changes)");
}

Verdict check_policy_context_sizes(const PluginRef& ref, const Options& options) {
  auto lib = load_library(ref.path);
  Findings f;
  std::string summary;
  for (const uint32_t size : {CRVIOS_FRAME_CONTEXT_SIZE_V1, CRVIOS_FRAME_CONTEXT_SIZE_V2,
                              static_cast<uint32_t>(sizeof(crvios_frame_context))}) {
    auto p = make_policy(*lib, ref.id);
    Findings one;
    const DriveResult r = drive_policy(p, canonical_estimator(), options, one, true, {}, true, size);
    size_t failed = 0;
    for (const std::string& line : r.log)
      if (line.find(" status=" + std::to_string(CRVIOS_OK) + " ") == std::string::npos &&
          line.find(" status=" + std::to_string(CRVIOS_ERR_BUFFER_TOO_SMALL) + " ") == std::string::npos)
        ++failed;
    const std::string which = size == CRVIOS_FRAME_CONTEXT_SIZE_V1   ? "the first host's context ("
                              : size == CRVIOS_FRAME_CONTEXT_SIZE_V2 ? "a host without the pose CPU time ("
                                                                     : "the full context (";
    if (one.failed()) f.fail(which + std::to_string(size) + " bytes): " + one.verdict("").message);
    if (failed > 0) f.fail(which + std::to_string(size) + " bytes): " + std::to_string(failed) + " calls did not answer OK");
    summary += (summary.empty() ? "" : "; ") + which + std::to_string(size) + " bytes): " + std::to_string(r.frames) +
               " frames, " + std::to_string(r.dropped) + " drops";
  }
  return f.verdict("decides on frame contexts of all three sizes: " + summary);
}

Verdict check_policy_requested_params(const PluginRef& ref, const Options& options) {
  auto lib = load_library(ref.path);
  Findings f;
  size_t changes = 0, frames = 0;
  for (const FakeEstimator& est : {canonical_estimator(), reduced_estimator()}) {
    auto p = make_policy(*lib, ref.id);
    Findings one;
    const DriveResult r = drive_policy(p, est, options, one, true);
    changes += r.changes;
    frames += r.frames;
    if (one.failed()) f.fail("with estimator '" + est.id + "': " + one.verdict("").message);
  }
  return f.verdict(std::to_string(changes) + " requested change(s) over " + std::to_string(frames) +
                   " frames, all declared, in bounds and at allowed times (two fake estimators)");
}

Verdict check_policy_bad_inputs(const PluginRef& ref, const Options&) {
  auto lib = load_library(ref.path);
  auto p = make_policy(*lib, ref.id);
  Findings f;
  const FakeEstimator est = canonical_estimator();
  plugin_host::Decision initial;
  if (!f.expect_status("start", p.start(est.context(), initial), CRVIOS_OK)) return f.verdict("");
  crvios_imu_sample imu = rest_sample();
  imu.gyro_i[0] = std::numeric_limits<double>::quiet_NaN();
  f.expect_status("add_imu with a NaN gyro value", p.add_imu(imu), CRVIOS_ERR_INVALID_ARGUMENT);
  imu = rest_sample();
  imu.accel_i[1] = std::numeric_limits<double>::infinity();
  f.expect_status("add_imu with an infinite accel value", p.add_imu(imu), CRVIOS_ERR_INVALID_ARGUMENT);
  crvios_resource_sample res{sizeof(crvios_resource_sample), 0, imu.t_ns, std::numeric_limits<double>::quiet_NaN(), 1.0};
  f.expect_status("add_resource with NaN core usage", p.add_resource(res), CRVIOS_ERR_INVALID_ARGUMENT);
  f.expect_status("add_imu of a valid sample afterwards", p.add_imu(rest_sample()), CRVIOS_OK);
  return f.verdict("NaN/Inf IMU and resource samples refused with INVALID_ARGUMENT");
}

Verdict check_policy_initializing_drop(const PluginRef& ref, const Options& options) {
  auto lib = load_library(ref.path);
  auto p = make_policy(*lib, ref.id);
  Findings f;
  const DriveResult r = drive_policy(p, canonical_estimator(), options, f, false);
  if (r.drops_while_initializing > 0)
    return {Outcome::Warn,
            "asked to drop " + std::to_string(r.drops_while_initializing) +
                " frame(s) while the estimator was initializing (the host overrides this)",
            nullptr};
  return f.verdict("no drop asked during the 10 initializing frames");
}

}  // namespace crvios::conformance
