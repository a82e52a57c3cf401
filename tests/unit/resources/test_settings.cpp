#include <doctest/doctest.h>

#include <string>

#include "crvios/host/error.hpp"
#include "crvios/host/resources/settings.hpp"

using crvios::resources::Mode;
using crvios::resources::parse_resource_settings;
using nlohmann::json;

namespace {

/// The message of the InputError the parse throws ("" when it does not throw).
std::string error_of(const char* text) {
  try {
    parse_resource_settings(json::parse(text), "p.json", "/resources");
  } catch (const crvios::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("resources: a complete valid section") {
  const auto s = parse_resource_settings(json::parse(R"({
      "mode": "virtual", "sample_period_s": 0.5, "core": 1,
      "cpu": {"cores": 4, "freq_max_ghz": 1.5, "freq_min_ghz": 0.6},
      "virtual": {"reference_freq_ghz": 2.0, "external_load": [[0, 5], [10, 20]]},
      "stress": {"start_s": 10, "period_s": 30, "duration_s": 8, "load_percent": 60, "method": "stress-ng"}})"),
                                         "p.json", "/resources");
  CHECK(s.mode == Mode::Virtual);
  CHECK(s.sample_period_s == 0.5);
  CHECK(s.core == 1);
  CHECK(*s.cpu.cores == 4);
  CHECK(*s.cpu.freq_max_ghz == 1.5);
  CHECK(*s.cpu.freq_min_ghz == 0.6);
  CHECK(*s.reference_freq_ghz == 2.0);
  REQUIRE(s.external_load.points.size() == 2);
  CHECK(s.stress.enabled);
  CHECK(s.stress.period_s == 30);
  CHECK(s.stress.load_percent == 60);
  CHECK(s.stress.method == "stress-ng");
}

TEST_CASE("resources: defaults") {
  const auto s = parse_resource_settings(json::object(), "p.json", "/resources");
  CHECK(s.mode == Mode::Proc);
  CHECK(s.sample_period_s == 1.0);
  CHECK(s.core == -1);
  CHECK_FALSE(s.stress.enabled);
  CHECK_FALSE(s.cpu.cores.has_value());
}

TEST_CASE("resources: errors name the file, the JSON path, what was expected and found") {
  CHECK(error_of(R"({"stress": {"duration_s": 2, "perod_s": 3}})") ==
        "p.json: /resources/stress/perod_s: unknown key (expected one of: duration_s, load_percent, method, "
        "period_s, start_s)");
  CHECK(error_of(R"({"mode": "real"})") ==
        "p.json: /resources/mode: expected one of \"proc\" | \"scripted\" | \"virtual\", found string \"real\"");
  CHECK(error_of(R"({"sample_period_s": "1"})") ==
        "p.json: /resources/sample_period_s: expected a number in (0, 3600], found string \"1\"");
  CHECK(error_of(R"({"sample_period_s": 0})") ==
        "p.json: /resources/sample_period_s: expected a number in (0, 3600], found number 0");
  CHECK(error_of(R"({"core": 1.5})") == "p.json: /resources/core: expected an integer in [-1, 1023], found number 1.5");
  CHECK(error_of(R"({"cpu": {"cores": 0}})") ==
        "p.json: /resources/cpu/cores: expected an integer in [1, 1024], found number 0");
  CHECK(error_of(R"({"cpu": {"freq_max_ghz": 1.5, "freq_min_ghz": 2.0}})").find(
            "/resources/cpu/freq_min_ghz: expected a value <= freq_max_ghz") != std::string::npos);
  CHECK(error_of(R"({"mode": "scripted"})").find("/resources/scripted: required") != std::string::npos);
  CHECK(error_of(R"({"scripted": [[0, 10]]})").find("/resources/scripted: only used with") != std::string::npos);
  CHECK(error_of(R"({"mode": "scripted", "scripted": [[0, 10], [0, 20]]})") ==
        "p.json: /resources/scripted/1/0: expected a time greater than the previous row's 0.000000, found number 0");
  CHECK(error_of(R"({"mode": "scripted", "scripted": [[0, 120]]})") ==
        "p.json: /resources/scripted/0/1: expected a number in [0, 100] (percent), found number 120");
  CHECK(error_of(R"({"mode": "scripted", "scripted": [[0]]})") ==
        "p.json: /resources/scripted/0: expected a [t_s, value] pair, found array [0]");
  CHECK(error_of(R"({"mode": "virtual", "virtual": {"external_load": {}}})") ==
        "p.json: /resources/virtual/external_load: expected a non-empty array of [t_s, value] pairs, found object {}");
  CHECK(error_of(R"({"stress": {"start_s": 1}})").find("/resources/stress/duration_s: required") != std::string::npos);
  CHECK(error_of(R"({"stress": {"duration_s": 5, "period_s": 4}})").find("/resources/stress/period_s") !=
        std::string::npos);
  CHECK(error_of(R"({"stress": {"duration_s": 5, "method": "stressng"}})") ==
        "p.json: /resources/stress/method: expected one of \"emulated\" | \"stress-ng\" | \"threads\", found string \"stressng\"");
  CHECK(error_of(R"({"stress": {"duration_s": 5, "method": "emulated"}})") ==
        "p.json: /resources/stress/method: \"emulated\" loads only an emulated board and needs \"mode\": "
        "\"virtual\"; use \"threads\" or \"stress-ng\" to load this machine");
  CHECK(error_of(R"({"mode": "virtual", "virtual": {"relative_ipc": 0}})")
            .find("/resources/virtual/relative_ipc: expected a number in (0, 10]") != std::string::npos);
  CHECK(error_of(R"([1])") == "p.json: /resources: expected an object, found array [1]");
}

TEST_CASE("TimeTable: piecewise constant, first value before the first point") {
  crvios::resources::TimeTable t;
  CHECK(t.at(3.0) == 0.0);
  t.points = {{1.0, 10.0}, {2.0, 50.0}, {4.0, 20.0}};
  CHECK(t.at(0.0) == 10.0);
  CHECK(t.at(1.0) == 10.0);
  CHECK(t.at(1.999) == 10.0);
  CHECK(t.at(2.0) == 50.0);
  CHECK(t.at(3.5) == 50.0);
  CHECK(t.at(4.0) == 20.0);
  CHECK(t.at(1e6) == 20.0);
}

TEST_CASE("StressSettings: periodic and single windows") {
  crvios::resources::StressSettings s;
  s.start_s = 10;
  s.period_s = 30;
  s.duration_s = 8;
  CHECK_FALSE(s.active_at(12));  // not enabled
  s.enabled = true;
  CHECK_FALSE(s.active_at(9.99));
  CHECK(s.active_at(10));
  CHECK(s.active_at(17.99));
  CHECK_FALSE(s.active_at(18));
  CHECK_FALSE(s.active_at(39.9));
  CHECK(s.active_at(40));
  CHECK(s.active_at(71));
  s.period_s = 0;  // once
  CHECK(s.active_at(11));
  CHECK_FALSE(s.active_at(41));
}
