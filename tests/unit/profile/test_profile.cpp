// Profile parsing and validation: every error path names the file, the JSON
// path, what was expected and what was found.
#include <doctest/doctest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "crvios/host/error.hpp"
#include "crvios/host/profile/param_check.hpp"
#include "crvios/host/profile/profile.hpp"

using crvios::profile::check_profile_text;
using crvios::profile::Issue;
using crvios::profile::Profile;
namespace fs = std::filesystem;

namespace {

std::vector<Issue> issues_of(const std::string& text, Profile* out = nullptr) {
  Profile p;
  auto issues = check_profile_text(text, "test.json", "/base", p);
  if (out != nullptr) *out = p;
  return issues;
}

bool any_issue(const std::vector<Issue>& issues, const std::string& path, const std::string& fragment) {
  for (const auto& i : issues)
    if (i.json_path == path && i.str().find(fragment) != std::string::npos) return true;
  return false;
}

std::string all(const std::vector<Issue>& issues) {
  std::string s;
  for (const auto& i : issues) s += i.str() + "\n";
  return s;
}

const char* kMinimal = R"({"name": "m", "estimator": {"plugin": "imu_dead_reckoning"}})";

}  // namespace

TEST_CASE("a minimal profile gets the documented defaults") {
  Profile p;
  const auto issues = issues_of(kMinimal, &p);
  REQUIRE_MESSAGE(issues.empty(), all(issues));
  CHECK(p.name == "m");
  CHECK(p.estimator.plugin == "imu_dead_reckoning");
  CHECK(p.estimator.params.empty());
  CHECK(p.estimator.config_json == "{}");
  CHECK(p.estimator.json_path == "/estimator");
  CHECK(p.policies.empty());
  CHECK(p.player.mode == crvios::profile::PlayerMode::Offline);
  CHECK(p.player.rate == 1.0);
  CHECK(p.player.queue_size == 2);
  CHECK(p.dataset.cameras == 2);
  CHECK(p.output.progress);
  CHECK(p.resources.mode == crvios::resources::Mode::Proc);
}

TEST_CASE("a full profile is read completely") {
  Profile p;
  const auto issues = issues_of(R"({
    "$schema": "./profile.schema.json",
    "name": "full-1", "description": "all sections",
    "estimator": {"plugin": "msckf", "params": {"frontend.max_features": 150, "backend.max_iterations": 5},
                  "config": {"nested": {"a": [1, 2]}}},
    "policies": [{"plugin": "region_init"},
                 {"plugin": "delta_thresholds", "params": {"delta0": 30.5}, "config": {"x": true}}],
    "resources": {"mode": "scripted", "scripted": [[0, 10], [5, 90]]},
    "player": {"mode": "realtime", "rate": 0.5, "queue_size": 3},
    "dataset": {"cameras": 1},
    "plugin_dirs": ["plugins", "/abs/dir"],
    "output": {"progress": false}
  })",
                               &p);
  REQUIRE_MESSAGE(issues.empty(), all(issues));
  CHECK(p.description == "all sections");
  CHECK(p.estimator.params.at("frontend.max_features") == 150);
  CHECK(p.estimator.params.at("backend.max_iterations") == 5);
  CHECK(nlohmann::json::parse(p.estimator.config_json) == nlohmann::json::parse(R"({"nested": {"a": [1, 2]}})"));
  REQUIRE(p.policies.size() == 2);
  CHECK(p.policies[0].plugin == "region_init");
  CHECK(p.policies[1].plugin == "delta_thresholds");
  CHECK(p.policies[1].json_path == "/policies/1");
  CHECK(p.policies[1].params.at("delta0") == 30.5);
  CHECK(p.resources.mode == crvios::resources::Mode::Scripted);
  CHECK(p.player.mode == crvios::profile::PlayerMode::Realtime);
  CHECK(p.player.rate == 0.5);
  CHECK(p.player.queue_size == 3);
  CHECK(p.dataset.cameras == 1);
  REQUIRE(p.plugin_dirs.size() == 2);
  CHECK(p.plugin_dirs[0] == fs::path("/base/plugins"));
  CHECK(p.plugin_dirs[1] == fs::path("/abs/dir"));
  CHECK_FALSE(p.output.progress);
  const auto resolved = p.resolved();
  CHECK(resolved["player"]["mode"] == "realtime");
  CHECK(resolved["policies"].size() == 2);
  CHECK(resolved["estimator"]["config"]["nested"]["a"][1] == 2);
  // The resolved form is itself a valid profile that reads back the same.
  Profile again;
  const auto again_issues = check_profile_text(resolved.dump(), "resolved.json", "/elsewhere", again);
  REQUIRE_MESSAGE(again_issues.empty(), all(again_issues));
  CHECK(again.resolved() == resolved);
}

TEST_CASE("a misspelled key is refused with its path and a hint") {
  const auto issues = issues_of(R"({"name": "m", "estimator": {"plugin": "x", "parmas": {"a": 1}}})");
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].json_path == "/estimator/parmas");
  CHECK(issues[0].file == "test.json");
  const std::string text = issues[0].str();
  CHECK(text.find("test.json: /estimator/parmas: unknown key 'parmas'") == 0);
  CHECK(text.find("did you mean 'params'?") != std::string::npos);
  CHECK(text.find("expected one of: plugin, params, config") != std::string::npos);
}

TEST_CASE("misspelled keys at every level get hints") {
  const auto issues = issues_of(R"({"name": "m", "estimator": {"plugin": "x"},
    "polices": [], "player": {"mdoe": "offline"}, "output": {"progres": true}, "zzzzzzzz": 1})");
  CHECK(any_issue(issues, "/polices", "did you mean 'policies'?"));
  CHECK(any_issue(issues, "/player/mdoe", "did you mean 'mode'?"));
  CHECK(any_issue(issues, "/output/progres", "did you mean 'progress'?"));
  CHECK(any_issue(issues, "/zzzzzzzz", "unknown key 'zzzzzzzz'"));
  CHECK_FALSE(any_issue(issues, "/zzzzzzzz", "did you mean"));
  CHECK(issues.size() == 4);
}

TEST_CASE("wrong types name what was expected and what was found") {
  const auto issues = issues_of(R"({"name": "m", "estimator": {"plugin": "x", "params": {"a": "five"},
    "config": [1]}, "player": {"rate": "fast", "queue_size": 2.5}, "output": {"progress": 1},
    "plugin_dirs": "plugins", "policies": {"plugin": "p"}})");
  CHECK(any_issue(issues, "/estimator/params/a", "expected a number, found string \"five\""));
  CHECK(any_issue(issues, "/estimator/config", "expected an object"));
  CHECK(any_issue(issues, "/estimator/config", "found an array"));
  CHECK(any_issue(issues, "/player/rate", "expected a number in (0, 1000], found string \"fast\""));
  CHECK(any_issue(issues, "/player/queue_size", "expected an integer in [1, 10000], found number 2.5"));
  CHECK(any_issue(issues, "/output/progress", "expected true or false, found number 1"));
  CHECK(any_issue(issues, "/plugin_dirs", "expected an array"));
  CHECK(any_issue(issues, "/policies", "expected an array"));
  CHECK(issues.size() == 7);
}

TEST_CASE("out-of-range values are refused") {
  const auto issues = issues_of(R"({"name": "m", "estimator": {"plugin": "x"},
    "player": {"rate": 0, "queue_size": 0}, "dataset": {"cameras": 3}})");
  CHECK(any_issue(issues, "/player/rate", "found number 0"));
  CHECK(any_issue(issues, "/player/queue_size", "found number 0"));
  CHECK(any_issue(issues, "/dataset/cameras", "expected an integer in [1, 2], found number 3"));
  CHECK(issues.size() == 3);
}

TEST_CASE("an unknown enum value gets the choices and a hint") {
  const auto issues = issues_of(R"({"name": "m", "estimator": {"plugin": "x"}, "player": {"mode": "realtme"}})");
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].json_path == "/player/mode");
  CHECK(issues[0].message.find("expected one of \"offline\" | \"realtime\"") != std::string::npos);
  CHECK(issues[0].message.find("did you mean 'realtime'?") != std::string::npos);
}

TEST_CASE("missing required keys are named") {
  auto issues = issues_of(R"({"description": "no name, no estimator"})");
  CHECK(any_issue(issues, "/name", "missing required key 'name'"));
  CHECK(any_issue(issues, "/estimator", "missing required key 'estimator'"));
  CHECK(issues.size() == 2);
  issues = issues_of(R"({"name": "m", "estimator": {"params": {}}, "policies": [{"plugin": "a"}, {}]})");
  CHECK(any_issue(issues, "/estimator/plugin", "missing required key 'plugin'"));
  CHECK(any_issue(issues, "/policies/1/plugin", "missing required key 'plugin'"));
  CHECK(issues.size() == 2);
}

TEST_CASE("bad ids and names are refused") {
  const auto issues = issues_of(R"({"name": "has space", "estimator": {"plugin": "Bad Id!"}})");
  CHECK(any_issue(issues, "/name", "found string \"has space\""));
  CHECK(any_issue(issues, "/estimator/plugin", "[a-z0-9_.-]+"));
}

TEST_CASE("JSON syntax errors give file:line:column") {
  const auto issues = issues_of("{\n  \"name\": \"m\",\n  \"estimator\": {\"plugin\": \"x\",}\n}\n");
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].file.find("test.json:3:") == 0);
  CHECK(issues[0].message.find("JSON syntax error") == 0);
  const auto truncated = issues_of("{\"name\": \"m\"");
  REQUIRE(truncated.size() == 1);
  CHECK(truncated[0].file.find("test.json:1:") == 0);
  const auto empty = issues_of("");
  REQUIRE(empty.size() == 1);
  CHECK(empty[0].str().find("JSON syntax error") != std::string::npos);
}

TEST_CASE("a number beyond a double is an issue with its line and column, not a json exception") {
  const auto issues = issues_of("{\n  \"name\": \"m\",\n  \"player\": {\"rate\": 1e400}\n}\n");
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].file == "test.json:3:22");  // the column of its first digit
  CHECK(issues[0].message.find("JSON number out of range") == 0);
  CHECK(issues[0].message.find("'1e400'") != std::string::npos);
}

TEST_CASE("duplicate keys are errors with their path") {
  const auto issues =
      issues_of(R"({"name": "m", "estimator": {"plugin": "x"}, "policies": [{"plugin": "a", "plugin": "b"}]})");
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].json_path == "/policies/0/plugin");
  CHECK(issues[0].message.find("duplicate key 'plugin'") != std::string::npos);
}

TEST_CASE("a bad resources section is reported through the resources parser") {
  const auto issues = issues_of(R"({"name": "m", "estimator": {"plugin": "x"}, "resources": {"mdoe": "proc"}})");
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].str().find("/resources") != std::string::npos);
  CHECK(issues[0].str().find("mdoe") != std::string::npos);
  const auto not_object = issues_of(R"({"name": "m", "estimator": {"plugin": "x"}, "resources": 3})");
  CHECK(any_issue(not_object, "/resources", "expected an object"));
}

TEST_CASE("every problem is collected, and load_profile throws them all") {
  const std::string text = R"({"name": "m", "estimator": {"plugin": "x", "parmas": {}},
    "player": {"rate": -1}, "dataset": {"cameras": "two"}})";
  CHECK(issues_of(text).size() == 3);
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "profile";
  fs::create_directories(dir);
  const fs::path file = dir / "bad.json";
  std::ofstream(file) << text;
  try {
    crvios::profile::load_profile(file);
    FAIL("expected InputError");
  } catch (const crvios::InputError& e) {
    const std::string what = e.what();
    CHECK(what.find("3 problems") != std::string::npos);
    CHECK(what.find(file.string() + ": /estimator/parmas") != std::string::npos);
    CHECK(what.find(file.string() + ": /player/rate") != std::string::npos);
    CHECK(what.find(file.string() + ": /dataset/cameras") != std::string::npos);
  }
  CHECK_THROWS_AS(crvios::profile::load_profile(dir / "absent.json"), crvios::InputError);
  CHECK_THROWS_AS(crvios::profile::load_profile(dir), crvios::InputError);
}

TEST_CASE("load_profile resolves plugin_dirs against the profile's folder") {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "profile" / "sub";
  fs::create_directories(dir);
  std::ofstream(dir / "p.json") << R"({"name": "m", "estimator": {"plugin": "x"}, "plugin_dirs": ["../plugins"]})";
  const Profile p = crvios::profile::load_profile(dir / "p.json");
  REQUIRE(p.plugin_dirs.size() == 1);
  CHECK(p.plugin_dirs[0] == fs::absolute(dir / ".." / "plugins").lexically_normal());
}

TEST_CASE("--set overrides estimator and policy parameters") {
  Profile p;
  REQUIRE(issues_of(R"({"name": "m", "estimator": {"plugin": "x"}, "policies": [{"plugin": "delta_thresholds"}]})", &p)
              .empty());
  crvios::profile::apply_override(p, "frontend.max_features=120");
  crvios::profile::apply_override(p, "delta_thresholds:delta0=12.5");
  CHECK(p.estimator.params.at("frontend.max_features") == 120);
  CHECK(p.policies[0].params.at("delta0") == 12.5);
  CHECK(p.source["estimator"]["params"]["frontend.max_features"] == 120);
  CHECK_THROWS_AS(crvios::profile::apply_override(p, "novalue"), crvios::InputError);
  CHECK_THROWS_AS(crvios::profile::apply_override(p, "a=abc"), crvios::InputError);
  CHECK_THROWS_AS(crvios::profile::apply_override(p, "a=1x"), crvios::InputError);
  try {
    crvios::profile::apply_override(p, "delta_thresold:delta0=1");
    FAIL("expected InputError");
  } catch (const crvios::InputError& e) {
    CHECK(std::string(e.what()).find("did you mean 'delta_thresholds'?") != std::string::npos);
  }
}

TEST_CASE("--set refuses an assignment that is not UTF-8, and keeps the profile writable") {
  Profile p;
  REQUIRE(issues_of(R"({"name": "m", "estimator": {"plugin": "x"}})", &p).empty());
  try {
    crvios::profile::apply_override(p, "\xff\xfe=1");
    FAIL("expected InputError");
  } catch (const crvios::InputError& e) {
    CHECK(std::string(e.what()).find("not valid UTF-8") != std::string::npos);
  }
  CHECK(p.estimator.params.empty());
  // Valid UTF-8 outside ASCII is no encoding problem (the param check
  // reports an unknown id later).
  crvios::profile::apply_override(p, "caf\xc3\xa9=2");
  CHECK(p.estimator.params.at("caf\xc3\xa9") == 2);
  CHECK_NOTHROW((void)p.resolved().dump());
}

namespace {
crvios_param_info info(const char* id, double lo, double hi, double def, bool integer) {
  crvios_param_info p{};
  p.struct_size = sizeof p;
  p.type = integer ? CRVIOS_PARAM_INTEGER : CRVIOS_PARAM_REAL;
  p.mutability = CRVIOS_PARAM_ONLINE;
  std::strncpy(p.id, id, sizeof p.id - 1);
  std::strncpy(p.name, id, sizeof p.name - 1);
  std::strncpy(p.unit, integer ? "" : "px", sizeof p.unit - 1);
  p.min_value = lo;
  p.max_value = hi;
  p.default_value = def;
  return p;
}
}  // namespace

TEST_CASE("params are checked against the plugin's descriptors") {
  crvios::profile::PluginSection s;
  s.plugin = "msckf";
  s.json_path = "/estimator";
  s.params = {{"frontend.max_features", 5000},
              {"frontend.max_featurs", 100},
              {"backend.max_iterations", 2.5},
              {"frontend.image_scale", 0.5},
              {"totally.unknown", 1}};
  const std::vector<crvios_param_info> declared = {info("frontend.max_features", 10, 1000, 150, true),
                                                   info("backend.max_iterations", 1, 20, 5, true),
                                                   info("frontend.image_scale", 0.25, 1, 1, false)};
  const auto issues = crvios::profile::check_params(s, declared, "p.json");
  CHECK(any_issue(issues, "/estimator/params/frontend.max_features", "expects a value in [10, 1000], found 5000"));
  CHECK(any_issue(issues, "/estimator/params/frontend.max_featurs", "did you mean 'frontend.max_features'?"));
  CHECK(any_issue(issues, "/estimator/params/backend.max_iterations", "expects an integer in [1, 20], found 2.5"));
  CHECK(any_issue(issues, "/estimator/params/totally.unknown", "it declares: frontend.max_features"));
  CHECK(issues.size() == 4);
  CHECK_THROWS_AS(crvios::profile::throw_if_any(issues), crvios::InputError);
  CHECK_NOTHROW(crvios::profile::throw_if_any({}));
}

TEST_CASE("the divergence section: defaults, values, and refusals with their JSON paths") {
  Profile p;
  REQUIRE(issues_of(R"({"name": "m", "estimator": {"plugin": "x"}})", &p).empty());
  CHECK(p.divergence.enabled);
  CHECK(p.divergence.action == crvios::profile::DivergenceAction::Stop);
  CHECK(p.divergence.max_speed_mps == 50.0);
  CHECK(p.divergence.max_position_sigma_m == 100.0);
  CHECK(p.resolved()["divergence"]["action"] == "stop");

  REQUIRE(issues_of(R"({"name": "m", "estimator": {"plugin": "x"},
    "divergence": {"action": "reset", "max_speed_mps": 20, "step_tolerance_m": 0.5, "max_resets": 3}})",
                    &p)
              .empty());
  CHECK(p.divergence.action == crvios::profile::DivergenceAction::Reset);
  CHECK(p.divergence.max_speed_mps == 20.0);
  CHECK(p.divergence.step_tolerance_m == 0.5);
  CHECK(p.divergence.max_resets == 3);
  CHECK(p.resolved()["divergence"]["max_resets"] == 3);

  const auto issues = issues_of(R"({"name": "m", "estimator": {"plugin": "x"},
    "divergence": {"action": "rest", "max_speed_mps": 0, "max_position_sigma": 5, "max_resets": -1}})");
  CHECK(any_issue(issues, "/divergence/action", "did you mean 'reset'?"));
  CHECK(any_issue(issues, "/divergence/max_speed_mps", "found number 0"));
  CHECK(any_issue(issues, "/divergence/max_position_sigma", "max_position_sigma_m"));
  CHECK(any_issue(issues, "/divergence/max_resets", "found number -1"));
  CHECK(issues.size() == 4);
}

TEST_CASE("dataset.topics: EuRoC's by default, global ROS names, resolved into the run's profile") {
  Profile p;
  REQUIRE(issues_of(kMinimal, &p).empty());
  CHECK(p.dataset.topics.cam0 == "/cam0/image_raw");
  CHECK(p.dataset.topics.cam1 == "/cam1/image_raw");
  CHECK(p.dataset.topics.imu == "/imu0");
  CHECK(p.dataset.topics.groundtruth.empty());
  CHECK(p.resolved()["dataset"]["topics"]["imu"] == "/imu0");

  const auto ok = issues_of(R"({"name": "m", "estimator": {"plugin": "x"},
    "dataset": {"topics": {"cam0": "/left/image", "imu": "/mavros/imu/data_raw", "groundtruth": "/vicon/body"}}})", &p);
  REQUIRE_MESSAGE(ok.empty(), all(ok));
  CHECK(p.dataset.topics.cam0 == "/left/image");
  CHECK(p.dataset.topics.cam1 == "/cam1/image_raw");
  CHECK(p.dataset.topics.imu == "/mavros/imu/data_raw");
  CHECK(p.dataset.topics.groundtruth == "/vicon/body");

  const auto bad = issues_of(R"({"name": "m", "estimator": {"plugin": "x"},
    "dataset": {"topics": {"cam0": "cam0 image", "imu": "", "gt": "/x"}}})");
  CHECK(any_issue(bad, "/dataset/topics/cam0", "expected a global ROS topic name"));
  CHECK(any_issue(bad, "/dataset/topics/imu", "found string \"\""));
  CHECK(any_issue(bad, "/dataset/topics/gt", "unknown key 'gt'"));
  CHECK(bad.size() == 3);
}

TEST_CASE("estimator isolation: default in_process, process with its timeout, refusals with their JSON paths") {
  Profile p;
  REQUIRE(issues_of(R"({"name": "m", "estimator": {"plugin": "x"}})", &p).empty());
  CHECK(p.isolation.mode == crvios::profile::Isolation::InProcess);
  CHECK(p.isolation.timeout_s == 5.0);
  CHECK(p.resolved()["estimator"]["isolation"] == "in_process");

  REQUIRE(issues_of(R"({"name": "m", "estimator": {"plugin": "x", "isolation": "process", "isolation_timeout_s": 0.5}})",
                    &p)
              .empty());
  CHECK(p.isolation.mode == crvios::profile::Isolation::Process);
  CHECK(p.isolation.timeout_s == 0.5);
  CHECK(p.resolved()["estimator"]["isolation"] == "process");
  CHECK(p.resolved()["estimator"]["isolation_timeout_s"] == 0.5);

  const auto issues = issues_of(R"({"name": "m", "estimator": {"plugin": "x", "isolation": "proces",
    "isolation_timeout_s": 0}, "policies": [{"plugin": "y", "isolation": "process"}]})");
  CHECK(any_issue(issues, "/estimator/isolation", "did you mean 'process'?"));
  CHECK(any_issue(issues, "/estimator/isolation_timeout_s", "found number 0"));
  // A policy runs where the policy chain runs: in the host.
  CHECK(any_issue(issues, "/policies/0/isolation", "unknown key"));
  CHECK(issues.size() == 3);
  CHECK(any_issue(issues_of(R"({"name": "m", "estimator": {"plugin": "x", "isolation_timeout": 1}})"),
                  "/estimator/isolation_timeout", "isolation_timeout_s"));
}

TEST_CASE("a duplicate key deep in a config is named by its whole path") {
  const auto issues = issues_of(R"({"name": "m", "estimator": {"plugin": "x", "config": {"a": [0, {"b": 1, "b": 2}]}}})");
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].json_path == "/estimator/config/a/1/b");
}

TEST_CASE("a profile nested deeper than 64 levels is one issue at its JSON path, with the limit, line and column") {
  // Root, estimator and config are 3 levels: 61 arrays in config make 64.
  const std::string prefix = R"({"name": "m", "estimator": {"plugin": "x", "config": {"a": )";
  const std::string suffix = "}}}";
  Profile p;
  REQUIRE(issues_of(prefix + std::string(61, '[') + std::string(61, ']') + suffix, &p).empty());
  CHECK(p.estimator.config_json == "{\"a\":" + std::string(61, '[') + std::string(61, ']') + "}");

  const auto issues = issues_of(prefix + std::string(62, '[') + std::string(62, ']') + suffix);
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].str() == "test.json: /estimator/config/a/0/0/0/0/0/…: JSON nested deeper than 64 levels (line 1, column " +
                               std::to_string(prefix.size() + 62) + ")");

  // Too deep for nlohmann::json's recursion (100,000 arrays overflowed the
  // stack); the closing brackets need not even be there.
  for (const size_t n : {size_t{100000}, size_t{1000000}}) {
    const auto arrays = issues_of(std::string(n, '[') + std::string(n, ']'));
    REQUIRE(arrays.size() == 1);
    CHECK(arrays[0].str() == "test.json: /0/0/0/0/0/0/0/0/…: JSON nested deeper than 64 levels (line 1, column 65)");
    std::string nested_objects = prefix;
    for (size_t i = 0; i < n; ++i) nested_objects += "{\"a\": ";
    const auto objects = issues_of(nested_objects);
    REQUIRE(objects.size() == 1);
    CHECK(objects[0].json_path == "/estimator/config/a/a/a/a/a/a/…");
    CHECK(objects[0].message.find("JSON nested deeper than 64 levels (line 1, column ") == 0);
  }
}

TEST_CASE("brackets inside a string are text, not nesting") {
  Profile p;
  const std::string brackets = std::string(100000, '[') + std::string(100000, '{');
  REQUIRE(issues_of(R"({"name": "m", "description": ")" + brackets + R"(", "estimator": {"plugin": "x"}})", &p).empty());
  CHECK(p.description == brackets);
}

TEST_CASE("a profile text over 16 MiB is refused before parsing; one of 16 MiB is read") {
  CHECK(crvios::profile::kMaxProfileBytes == 16u << 20);
  const std::string head = R"({"name": "m", "estimator": {"plugin": "x"}, "description": ")";
  const std::string tail = "\"}";
  const std::string at_limit = head + std::string(crvios::profile::kMaxProfileBytes - head.size() - tail.size(), 'x') + tail;
  REQUIRE(at_limit.size() == crvios::profile::kMaxProfileBytes);
  CHECK(issues_of(at_limit).empty());
  const auto over = issues_of(head + "x" + at_limit.substr(head.size()));
  REQUIRE(over.size() == 1);
  CHECK(over[0].str() == "test.json: larger than 16 MiB, the most a profile may be (profiles are a few KB)");

  // A file is read no further than the limit: a larger one is refused the same way.
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "profile";
  fs::create_directories(dir);
  const fs::path big = dir / "big.json";
  std::ofstream(big, std::ios::binary) << at_limit << std::string(1 << 20, ' ');
  CHECK(crvios::profile::read_profile_file(big).size() == crvios::profile::kMaxProfileBytes + 1);
  CHECK_THROWS_WITH_AS(crvios::profile::load_profile(big),
                       ("profile " + big.string() + " has 1 problem:\n  " + big.string() +
                        ": larger than 16 MiB, the most a profile may be (profiles are a few KB)")
                           .c_str(),
                       crvios::InputError);
  const fs::path exact = dir / "exact.json";
  std::ofstream(exact, std::ios::binary) << at_limit;
  CHECK(crvios::profile::read_profile_file(exact) == at_limit);
  CHECK(crvios::profile::load_profile(exact).name == "m");
}

TEST_CASE("estimator.warm_restart: default true, false for cold restarts, a non-boolean refused with its path") {
  Profile p;
  REQUIRE(issues_of(R"({"name": "m", "estimator": {"plugin": "x"}})", &p).empty());
  CHECK(p.isolation.warm_restart);
  CHECK(p.resolved()["estimator"]["warm_restart"] == true);
  REQUIRE(issues_of(R"({"name": "m", "estimator": {"plugin": "x", "warm_restart": false}})", &p).empty());
  CHECK_FALSE(p.isolation.warm_restart);
  CHECK(p.resolved()["estimator"]["warm_restart"] == false);
  const auto issues = issues_of(R"({"name": "m", "estimator": {"plugin": "x", "warm_restart": "yes"}})");
  REQUIRE(issues.size() == 1);
  CHECK(any_issue(issues, "/estimator/warm_restart", "found string \"yes\""));
  CHECK(any_issue(issues_of(R"({"name": "m", "estimator": {"plugin": "x", "warm_start": true}})"),
                  "/estimator/warm_start", "warm_restart"));
}
