// Warm restarts (crvios.warm_start/1) of an isolated msckf through the host,
// on a short rendered sequence, with faults injected by CRVIOS_FAULT_INJECT:
// after its worker crashes or hangs in flight the fresh instance continues
// the trajectory where it was, in the same world frame; with warm_restart
// false it is a cold start, which a static initializer cannot make in motion.
#include <crvios/host/eval/trajectory.hpp>
#include <crvios/test_support/runs.hpp>
#include <crvios/test_support/sequences.hpp>

#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

namespace fs = std::filesystem;

namespace {

constexpr uint64_t kFaultFrame = 90;  // 4.5 s: in motion (the first 2 s are at rest)

/// The fault's frame time and the poses around it.
struct AroundFault {
  int64_t fault_t_ns = 0;
  std::optional<crvios::eval::StampedPose> before, after;
};

fs::path rendered() {
  static const fs::path data = [] {
    const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "msckf_warm_restart" / "data";
    const crvios::sim::SimResult sim = crvios::test_support::render_preset(dir, crvios::sim::Preset::Medium, 7.0, 4);
    REQUIRE(sim.frames > 120);
    return dir;
  }();
  return data;
}

/// Runs the isolated msckf with `faults` injected; `extra` adds estimator keys.
crvios::run::RunResult run_with_faults(const std::string& name, const std::string& faults, const std::string& extra) {
  std::string profile = crvios::test_support::kMsckfProfile;
  const std::string anchor = "\"config\": {}";
  profile.replace(profile.find(anchor), anchor.size(), anchor + ", \"isolation\": \"process\"" + extra);
  setenv("CRVIOS_FAULT_INJECT", faults.c_str(), 1);
  const fs::path out = fs::path(CRVIOS_TEST_TMP_DIR) / "msckf_warm_restart" / name;
  crvios::run::RunResult r = crvios::test_support::run_profile_text(profile, rendered(), out);
  unsetenv("CRVIOS_FAULT_INJECT");
  return r;
}

AroundFault around_fault(const crvios::run::RunResult& r) {
  AroundFault a;
  for (const auto& row : crvios::test_support::read_frames_csv(r.out_dir / "frames.csv"))
    if (row.at("frame_index") == std::to_string(kFaultFrame)) a.fault_t_ns = std::stoll(row.at("t_ns"));
  REQUIRE(a.fault_t_ns > 0);
  for (const auto& pose : crvios::eval::read_trajectory((r.out_dir / "trajectory.tum").string())) {
    if (pose.t_ns < a.fault_t_ns) a.before = pose;
    if (pose.t_ns > a.fault_t_ns && !a.after) a.after = pose;
  }
  REQUIRE(a.before);
  return a;
}

/// The restart column of the first frame after the fault's.
std::string restart_after_fault(const crvios::run::RunResult& r) {
  for (const auto& row : crvios::test_support::read_frames_csv(r.out_dir / "frames.csv"))
    if (row.at("frame_index") == std::to_string(kFaultFrame + 1)) return row.at("restart");
  return "?";
}

/// The run completed with one restart of kind `start` ("warm", "cold"),
/// counted and marked on the first frame after the fault.
void check_one_restart(const crvios::run::RunResult& r, const std::string& start, const std::string& reason) {
  const nlohmann::json& s = r.summary;
  CHECK(s["status"] == "completed");
  REQUIRE(s["estimator_restarts"] == 1);
  const nlohmann::json& event = s["estimator_restart_events"][0];
  CHECK(event["frame_index"] == kFaultFrame);
  CHECK(event["start"] == start);
  if (reason == "timeout") CHECK(event["reason"] == "timeout");
  CHECK(s["warm_starts"] == (start == "warm" ? 1 : 0));
  CHECK(s["cold_starts"] == (start == "cold" ? 1 : 0));
  CHECK(restart_after_fault(r) == start);
}

}  // namespace

TEST_CASE("an isolated msckf crashing in flight restarts warm: poses resume at once, where they were") {
  const crvios::run::RunResult r = run_with_faults("crash_warm", "crash@" + std::to_string(kFaultFrame), "");
  const nlohmann::json& s = r.summary;
  check_one_restart(r, "warm", "crash");
  const AroundFault a = around_fault(r);
  REQUIRE(a.after);
  const double gap_s = static_cast<double>(a.after->t_ns - a.fault_t_ns) * 1e-9;
  const double jump_m = (a.after->p - a.before->p).norm();
  MESSAGE("warm restart: first pose " << gap_s << " s after the fault, " << jump_m << " m from the last one before, "
                                      << "ATE " << s["ate_trans_rmse_m"] << " m");
  CHECK(gap_s <= 0.2);
  // Two frame periods at the render's speed (below 1.5 m/s), not a jump.
  CHECK(jump_m < 0.15);
  CHECK(a.after->p.norm() > 0.3);  // not back at the origin
  CHECK(s["ate_trans_rmse_m"].get<double>() < 0.1);
}

TEST_CASE("with warm_restart false the same crash is a cold start: no pose for the static initializer in motion") {
  const crvios::run::RunResult r =
      run_with_faults("crash_cold", "crash@" + std::to_string(kFaultFrame), ", \"warm_restart\": false");
  check_one_restart(r, "cold", "crash");
  const AroundFault a = around_fault(r);
  CHECK((!a.after || a.after->t_ns - a.fault_t_ns > 200'000'000));
}

TEST_CASE("an isolated msckf hanging in flight is killed after the timeout and restarts warm") {
  const crvios::run::RunResult r =
      run_with_faults("hang_warm", "hang@" + std::to_string(kFaultFrame), ", \"isolation_timeout_s\": 0.5");
  check_one_restart(r, "warm", "timeout");
  const AroundFault a = around_fault(r);
  REQUIRE(a.after);
  CHECK(static_cast<double>(a.after->t_ns - a.fault_t_ns) * 1e-9 <= 0.2);
  CHECK((a.after->p - a.before->p).norm() < 0.15);
}

TEST_CASE("a bad CRVIOS_FAULT_INJECT ends the run before any worker starts, naming it") {
  std::string message;
  try {
    run_with_faults("bad_spec", "crash@ninety", "");
  } catch (const std::exception& e) {
    message = e.what();
  }
  unsetenv("CRVIOS_FAULT_INJECT");
  CHECK(message.find("CRVIOS_FAULT_INJECT=\"crash@ninety\"") != std::string::npos);
}
