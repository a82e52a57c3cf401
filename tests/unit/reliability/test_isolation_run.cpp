// Estimator isolation through run_profile on a tiny EuRoC folder: a worker
// that crashes or hangs on its N-th frame is replaced and counted; the
// divergence reset and the worker restart share one replacement path; the
// isolated instance forwards the ABI calls (its parameters, states, CPU).
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <fstream>

#include "crvios/host/profile/profile.hpp"
#include "crvios/host/run/run.hpp"
#include "fixture.hpp"

namespace t = crvios::test;
using nlohmann::json;

namespace {

constexpr int kFrames = 20;
constexpr int kFaultFrame = 6;

json read_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}

json run_isolated(const std::string& name, const json& estimator, const json& divergence = json::object()) {
  const t::TestSet set = t::make_test_set("isolation_" + name, kFrames);
  json section = estimator;
  section["isolation"] = "process";
  const json profile_json = {{"name", "isolation-" + name},
                             {"estimator", section},
                             {"plugin_dirs", {CRVIOS_TEST_BROKEN_PLUGIN_DIR}},
                             {"divergence", divergence},
                             {"output", {{"progress", false}}}};
  const crvios::profile::Profile profile =
      crvios::profile::parse_profile_text(profile_json.dump(), "isolation.json", set.root);
  crvios::run::RunOptions options;
  options.dataset = set.root;
  options.out_dir = std::string(CRVIOS_TEST_TMP_DIR) + "/reliability/isolation_" + name;
  options.progress = false;
  std::filesystem::remove_all(options.out_dir);
  return read_json(crvios::run::run_profile(profile, options).out_dir / "summary.json");
}

}  // namespace

TEST_CASE("a worker crashing on its 7th frame is replaced twice in 20 frames; the run completes") {
  const json s = run_isolated("crash", {{"plugin", "crash_on_frame"}, {"config", {{"fault_frame", kFaultFrame}}}});
  CHECK(s["status"] == "completed");
  CHECK(s["estimator_isolation"] == "process");
  REQUIRE(s["estimator_restarts"] == 2);
  const json& events = s["estimator_restart_events"];
  CHECK(events[0]["frame_index"] == kFaultFrame);
  CHECK(events[1]["frame_index"] == 2 * kFaultFrame + 1);
  // A sanitizer build's worker reports the SIGSEGV and exits instead of dying of it.
  const std::string reason = events[0]["reason"];
  CHECK((reason == "SIGSEGV" || reason.rfind("exit ", 0) == 0));
  CHECK(events[0]["frames_lost"] == 1);
  CHECK(events[0]["recovery_seconds"].get<double>() > 0);
  CHECK(s["frames_total"] == kFrames);
  CHECK(s["frames_failed"] == 2);
  CHECK(s["poses_written"] == kFrames - 2);
  CHECK(s["estimator_worker_cpu_seconds"].get<double>() > 0);
}

TEST_CASE("a worker that hangs is killed after isolation_timeout_s and replaced") {
  const json s = run_isolated("hang", {{"plugin", "hang_on_frame"},
                                       {"config", {{"fault_frame", kFaultFrame}}},
                                       {"isolation_timeout_s", 0.2}});
  CHECK(s["status"] == "completed");
  REQUIRE(s["estimator_restarts"] == 2);
  CHECK(s["estimator_restart_events"][0]["reason"] == "timeout");
  CHECK(s["frames_processed"] == kFrames - 2);
}

TEST_CASE("an isolated estimator's divergence reset replaces its worker, and is no restart") {
  const json s = run_isolated("diverging", {{"plugin", "diverging"}, {"config", {{"fault_frame", kFaultFrame}, {"fault", "jump"}}}},
                              {{"action", "reset"}});
  CHECK(s["estimator_resets"] == 2);
  CHECK(s["estimator_restarts"] == 0);
  CHECK(s["divergences"][0]["criterion"] == "position_jump");
  CHECK(s["poses_written"] == kFrames - 2);
}

TEST_CASE("a plugin that refuses to be created in its worker names itself and why") {
  const t::TestSet set = t::make_test_set("isolation_refused", 2);
  const json profile_json = {{"name", "refused"},
                             {"estimator", {{"plugin", "crash_on_frame"}, {"isolation", "process"}}},
                             {"plugin_dirs", {CRVIOS_TEST_BROKEN_PLUGIN_DIR}},
                             {"output", {{"progress", false}}}};
  const crvios::profile::Profile profile =
      crvios::profile::parse_profile_text(profile_json.dump(), "refused.json", set.root);
  crvios::run::RunOptions options;
  options.dataset = set.root;
  options.out_dir = std::string(CRVIOS_TEST_TMP_DIR) + "/reliability/isolation_refused";
  options.progress = false;
  std::string message;
  try {
    crvios::run::run_profile(profile, options);
  } catch (const std::exception& e) {
    message = e.what();
  }
  CHECK(message.find("/estimator/config") != std::string::npos);
  CHECK(message.find("(in its worker process): estimator 'crash_on_frame'") != std::string::npos);
  CHECK(message.find("expected {\"fault_frame\": N}") != std::string::npos);
}
