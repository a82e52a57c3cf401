// Runs a function in a forked child process under a timeout and brings its
// verdict back through a pipe, so that a crash or a hang of plugin code is an
// outcome, not the end of the suite.
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <string>

#include "crvios/host/conformance/report.hpp"

namespace crvios::conformance {

struct Verdict {
  Outcome outcome = Outcome::Pass;
  std::string message;
  nlohmann::json data;  ///< anything the parent needs back (e.g. plugin ids)
};

/// Forks; the child runs `body` (an exception becomes Fail with its text),
/// writes the verdict to a pipe and _exits. The parent waits at most
/// `timeout_s`: a child killed by a signal gives Crash (naming the signal),
/// a child still running is killed and gives Timeout, a child that exits
/// without a verdict (e.g. a sanitizer abort) gives Crash with its exit code.
/// The child's stdout is redirected to stderr so plugin output never mixes
/// with the report. `seconds` receives the wall time.
Verdict run_in_child(const std::function<Verdict()>& body, double timeout_s, double* seconds = nullptr);

}  // namespace crvios::conformance
