#include <doctest/doctest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "child.hpp"
#include "crvios/host/conformance/elf_symbols.hpp"
#include "crvios/host/conformance/report.hpp"

using namespace crvios::conformance;

TEST_CASE("run_in_child classifies verdicts, exceptions, signals, silent exits and hangs") {
  Verdict v = run_in_child([] { return Verdict{Outcome::Warn, "hello", {{"x", 3}}}; }, 5.0);
  CHECK(v.outcome == Outcome::Warn);
  CHECK(v.message == "hello");
  CHECK(v.data["x"] == 3);

  v = run_in_child([]() -> Verdict { throw std::runtime_error("boom"); }, 5.0);
  CHECK(v.outcome == Outcome::Fail);
  CHECK(v.message == "exception: boom");

  v = run_in_child([]() -> Verdict {
    ::raise(SIGSEGV);
    return {};
  }, 5.0);
  CHECK(v.outcome == Outcome::Crash);
  CHECK(v.message.find("signal 11") != std::string::npos);

  v = run_in_child([]() -> Verdict { ::_exit(3); }, 5.0);
  CHECK(v.outcome == Outcome::Crash);
  CHECK(v.message.find("status 3 without reporting") != std::string::npos);

  double seconds = 0;
  v = run_in_child([]() -> Verdict {
    for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
  }, 0.3, &seconds);
  CHECK(v.outcome == Outcome::Timeout);
  CHECK(seconds >= 0.3);
  CHECK(seconds < 3.0);
}

TEST_CASE("a mandatory check fails the suite unless it passes, warns or skips") {
  CheckResult r;
  r.mandatory = true;
  for (Outcome o : {Outcome::Fail, Outcome::Crash, Outcome::Timeout}) {
    r.outcome = o;
    CHECK(fails_suite(r));
  }
  for (Outcome o : {Outcome::Pass, Outcome::Warn, Outcome::Skip}) {
    r.outcome = o;
    CHECK_FALSE(fails_suite(r));
  }
  r.mandatory = false;
  r.outcome = Outcome::Crash;
  CHECK_FALSE(fails_suite(r));
}

namespace {
std::vector<std::string> names(const std::string& path) {
  std::vector<std::string> out;
  for (const auto& s : exported_symbols(path)) out.push_back(s.name);
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

TEST_CASE("exported_symbols reads .dynsym without loading the file") {
  CHECK(names(std::string(CRVIOS_TEST_PLUGIN_DIR) + "/crvios_c_examples.so") == std::vector<std::string>{"crvios_entry"});
  CHECK(names(std::string(CRVIOS_TEST_BROKEN_PLUGIN_DIR) + "/crvios_broken.so") ==
        std::vector<std::string>{"crvios_broken_leaked_helper", "crvios_entry"});
  // A C++ shared library exports plenty, weak template symbols among them.
  const std::string cxx = "/usr/lib/x86_64-linux-gnu/libboost_filesystem.so.1.74.0";
  if (std::ifstream(cxx).good()) {
    const auto symbols = exported_symbols(cxx);
    CHECK(symbols.size() > 20);
    CHECK(std::any_of(symbols.begin(), symbols.end(), [](const ExportedSymbol& s) { return s.weak; }));
  }
  std::filesystem::create_directories(CRVIOS_TEST_TMP_DIR);
  const std::string junk = std::string(CRVIOS_TEST_TMP_DIR) + "/not_elf.so";
  std::ofstream(junk) << "text";
  CHECK_THROWS_WITH_AS(exported_symbols(junk), doctest::Contains("not an ELF file"), std::runtime_error);
  // A truncated ELF: the header of a real one, cut short.
  std::ifstream real(std::string(CRVIOS_TEST_PLUGIN_DIR) + "/crvios_c_examples.so", std::ios::binary);
  std::string head(200, '\0');
  real.read(head.data(), static_cast<std::streamsize>(head.size()));
  const std::string cut = std::string(CRVIOS_TEST_TMP_DIR) + "/cut.so";
  std::ofstream(cut, std::ios::binary) << head;
  CHECK_THROWS_WITH_AS(exported_symbols(cut), doctest::Contains("outside the file"), std::runtime_error);
}
