// An estimator plugin in a child process (profile: estimator.isolation
// "process"): the host holds an EstimatorInstance whose vtable is the
// host's own, forwarding every ABI call to crvios-estimator-worker, which
// loads the plugin and makes the call there (host/src/run/worker_protocol.hpp).
// The player, the policy chain and the stage times see an ordinary
// estimator; a crash or a hang of the plugin kills only the worker.
//
// Why fork+exec (posix_spawn) and not fork alone: the host is
// multi-threaded when a restart happens (reader thread, estimator thread,
// OpenCV's pool, the stress thread); a forked child of a threaded process
// may only call async-signal-safe functions until it execs, and loading a
// plugin and running it would take locks (malloc, the loader's) another
// thread held at the fork. A fresh executable has none of that.
//
// When the worker dies (a signal, an exit, a closed socket) or does not
// answer a call within the timeout (it is then killed with SIGKILL), the
// call returns CRVIOS_ERR_INTERNAL, every later call too, last_error says
// what happened, and worker_link_of(instance)->failure() holds it: the
// player then replaces the instance (Player: estimator restarts).
#pragma once

#include <crvios/crvios.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "crvios/host/plugin_host/instances.hpp"

namespace crvios::run {

struct IsolationSpec {
  std::string library_path;  ///< the plugin's library file
  std::string plugin_id;
  std::string config_json = "{}";
  crvios_calibration calibration{};
  /// Longest wait for the answer to one call. Creating and starting get at
  /// least kMinSetupTimeout_s (loading a library and its dependencies).
  double timeout_s = 5.0;
  /// The worker executable; "" = worker_executable().
  std::string worker_path;
};

inline constexpr double kMinSetupTimeout_s = 10.0;

/// How the worker ended.
struct WorkerFailure {
  /// "SIGSEGV" (a signal's name), "timeout", "exit <status>" or "closed"
  /// (the socket closed, the worker not reaped within the wait).
  std::string reason;
  std::string detail;     ///< one sentence for the log, naming the call
  int64_t detected_ns = 0;  ///< CLOCK_MONOTONIC
};

/// add_imu samples the worker's estimator refused (add_imu answers at once
/// on the host's side; the worker's answers come with the next reply).
struct ImuRefusal {
  int64_t t_ns = 0;  ///< the first refused sample of a batch
  int32_t status = 0;
  std::string error;
  uint32_t count = 1;  ///< refused samples of that batch
};

/// What the player reads of an isolated instance besides the ABI calls.
class WorkerLink {
 public:
  virtual ~WorkerLink() = default;
  virtual const std::optional<WorkerFailure>& failure() const = 0;
  /// The worker thread's CPU time in the last add_frame.
  virtual int64_t last_frame_cpu_ns() const = 0;
  /// The worker process's CPU time as of its last answer.
  virtual int64_t worker_cpu_ns() const = 0;
  /// Gives the worker the calling thread's CPU affinity (the player's
  /// pinned estimator thread): the estimator keeps running on that core.
  virtual void adopt_affinity() const = 0;
  virtual int pid() const = 0;
  /// The player's index of the frame the next add_frame carries; the
  /// worker's fault injection (CRVIOS_FAULT_INJECT) counts by it.
  virtual void next_frame_index(uint64_t frame_index) const = 0;
  /// The refusals reported since the last take.
  virtual std::vector<ImuRefusal> take_imu_refusals() const = 0;
};

/// Starts a worker and creates the estimator in it (not started). Throws
/// crvios::PluginError: no worker executable, the worker did not come up,
/// the plugin refused to be created (its text); crvios::InputError: a bad
/// CRVIOS_FAULT_INJECT (test-only fault injection, fault_injection.hpp).
plugin_host::EstimatorInstance spawn_isolated_estimator(const IsolationSpec& spec);

/// The link of an instance made by spawn_isolated_estimator; nullptr for
/// any other (an in-process plugin).
const WorkerLink* worker_link_of(const plugin_host::EstimatorInstance& instance);

/// $CRVIOS_ESTIMATOR_WORKER, else crvios-estimator-worker next to the
/// running executable (build/bin, <prefix>/bin), else the install's.
std::string worker_executable();

}  // namespace crvios::run
