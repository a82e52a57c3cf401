// Fault injection for tests of estimator isolation, with any estimator:
// CRVIOS_FAULT_INJECT="crash@400,crash@800,hang@1200" makes the isolated
// estimator's worker (crvios-estimator-worker) die of SIGSEGV, or stop
// answering, in the add_frame of those frame indices (the player's
// frame_index, as frames.csv numbers them). A hang is ended by the host's
// call timeout (estimator.isolation_timeout_s). Test-only: a run with it is
// no measurement of the estimator, and it has no profile key so that no
// shipped profile can carry it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace crvios::run {

inline constexpr const char* kFaultInjectEnv = "CRVIOS_FAULT_INJECT";

struct InjectedFault {
  enum class Kind { Crash, Hang };
  Kind kind = Kind::Crash;
  uint64_t frame_index = 0;
};

/// Parses a comma-separated list of crash@N / hang@N (N a frame index).
/// Throws crvios::InputError naming CRVIOS_FAULT_INJECT, the bad item and
/// what was expected. "" gives no fault.
std::vector<InjectedFault> parse_fault_spec(const std::string& spec);

/// $CRVIOS_FAULT_INJECT parsed; empty when unset.
std::vector<InjectedFault> faults_from_environment();

}  // namespace crvios::run
