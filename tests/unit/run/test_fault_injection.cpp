// CRVIOS_FAULT_INJECT, the test-only fault injection of estimator isolation:
// what it accepts, and the error a bad spec gets.
#include <doctest/doctest.h>

#include <string>

#include "crvios/host/error.hpp"
#include "crvios/host/run/fault_injection.hpp"

using crvios::run::InjectedFault;
using crvios::run::parse_fault_spec;

namespace {

std::string error_of(const std::string& spec) {
  try {
    parse_fault_spec(spec);
  } catch (const crvios::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("a fault spec lists crash@N and hang@N by frame index") {
  CHECK(parse_fault_spec("").empty());
  const auto faults = parse_fault_spec("crash@400,crash@800,hang@1200");
  REQUIRE(faults.size() == 3);
  CHECK(faults[0].kind == InjectedFault::Kind::Crash);
  CHECK(faults[0].frame_index == 400);
  CHECK(faults[1].frame_index == 800);
  CHECK(faults[2].kind == InjectedFault::Kind::Hang);
  CHECK(faults[2].frame_index == 1200);
}

TEST_CASE("a bad fault spec names the variable, the item and what was expected") {
  for (const char* bad : {"crash", "crash@", "boom@3", "crash@-1", "crash@1,", "hang@1x", "crash@1;hang@2", ",crash@1"}) {
    const std::string e = error_of(bad);
    INFO(bad << ": " << e);
    CHECK(e.find("CRVIOS_FAULT_INJECT") != std::string::npos);
    CHECK(e.find("expected crash@N or hang@N") != std::string::npos);
  }
  CHECK(error_of("crash@1,boom@2").find("item \"boom@2\"") != std::string::npos);
}
