// Results of the plugin conformance suite.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace crvios::conformance {

enum class Outcome { Pass, Fail, Warn, Skip, Crash, Timeout };

/// "pass", "fail", "warn", "skip", "crash", "timeout".
const char* outcome_name(Outcome o);

struct CheckResult {
  std::string id;      ///< e.g. "params.refusals"
  std::string plugin;  ///< plugin id; empty for library-level checks
  bool mandatory = true;
  Outcome outcome = Outcome::Skip;
  std::string message;
  double seconds = 0;  ///< wall time of the check, child process included
};

/// A check that makes the suite fail: a mandatory check that did not pass
/// (Warn and Skip do not fail the suite).
bool fails_suite(const CheckResult& r);

struct LibraryReport {
  std::string path;
  std::vector<std::string> plugins;  ///< ids found in the library
  std::vector<CheckResult> results;
  double seconds = 0;
  bool passed() const;
};

struct Report {
  std::vector<LibraryReport> libraries;
  bool passed() const;
};

nlohmann::json to_json(const Report& report);
/// Human-readable table, one line per check, and a summary line per library.
std::string to_text(const Report& report, bool color);

}  // namespace crvios::conformance
