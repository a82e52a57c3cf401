#include "crvios/host/conformance/report.hpp"

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace crvios::conformance {

const char* outcome_name(Outcome o) {
  switch (o) {
    case Outcome::Pass: return "pass";
    case Outcome::Fail: return "fail";
    case Outcome::Warn: return "warn";
    case Outcome::Skip: return "skip";
    case Outcome::Crash: return "crash";
    case Outcome::Timeout: return "timeout";
  }
  return "?";
}

bool fails_suite(const CheckResult& r) {
  return r.mandatory && (r.outcome == Outcome::Fail || r.outcome == Outcome::Crash || r.outcome == Outcome::Timeout);
}

bool LibraryReport::passed() const {
  for (const CheckResult& r : results)
    if (fails_suite(r)) return false;
  return true;
}

bool Report::passed() const {
  for (const LibraryReport& l : libraries)
    if (!l.passed()) return false;
  return !libraries.empty();
}

nlohmann::json to_json(const Report& report) {
  nlohmann::json libs = nlohmann::json::array();
  for (const LibraryReport& l : report.libraries) {
    nlohmann::json checks = nlohmann::json::array();
    for (const CheckResult& r : l.results)
      checks.push_back({{"id", r.id},
                        {"plugin", r.plugin},
                        {"mandatory", r.mandatory},
                        {"outcome", outcome_name(r.outcome)},
                        {"message", r.message},
                        {"seconds", r.seconds}});
    libs.push_back({{"path", l.path},
                    {"plugins", l.plugins},
                    {"passed", l.passed()},
                    {"seconds", l.seconds},
                    {"checks", checks}});
  }
  return {{"passed", report.passed()}, {"libraries", libs}};
}

std::string to_text(const Report& report, bool color) {
  std::ostringstream out;
  const auto paint = [&](Outcome o) -> std::string {
    std::string name = outcome_name(o);
    for (char& c : name) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    if (!color) return name;
    const char* code = o == Outcome::Pass ? "32" : o == Outcome::Warn || o == Outcome::Skip ? "33" : "31";
    return std::string("\033[") + code + "m" + name + "\033[0m";
  };
  for (const LibraryReport& l : report.libraries) {
    out << l.path << "\n";
    for (const CheckResult& r : l.results) {
      char left[160];
      std::snprintf(left, sizeof left, "  %-40s %-20s %s ", r.id.c_str(), r.plugin.c_str(), r.mandatory ? "M" : "O");
      out << left << paint(r.outcome);
      if (!r.message.empty()) out << "  " << r.message;
      out << "\n";
    }
    size_t pass = 0, warn = 0, bad = 0, skip = 0;
    for (const CheckResult& r : l.results) {
      if (r.outcome == Outcome::Pass) ++pass;
      else if (r.outcome == Outcome::Warn) ++warn;
      else if (r.outcome == Outcome::Skip) ++skip;
      else ++bad;
    }
    char summary[200];
    std::snprintf(summary, sizeof summary, "  => %s: %zu passed, %zu warnings, %zu skipped, %zu failed (%.2f s)\n",
                  l.passed() ? "CONFORMS" : "DOES NOT CONFORM", pass, warn, skip, bad, l.seconds);
    out << summary;
  }
  return out.str();
}

}  // namespace crvios::conformance
