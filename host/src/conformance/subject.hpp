// The instance under test, seen through what both kinds share (parameters,
// start, a data stream), so that parameter checks are written once.
#pragma once

#include <functional>
#include <memory>

#include "common.hpp"
#include "synthetic.hpp"

namespace crvios::conformance {

class Subject {
 public:
  virtual ~Subject() = default;
  virtual std::vector<crvios_param_info> params() const = 0;
  virtual int32_t get(const char* id, double* value) const = 0;
  virtual int32_t set(const char* id, double value) = 0;
  virtual int32_t start() = 0;
  /// Streams synthetic data through the started instance; calls `between`
  /// after every frame with its index. Problems of the stream go to `f`.
  virtual void stream(const Options& options, Findings& f, const std::function<void(size_t)>& between) = 0;
};

/// Creates a fresh instance of the plugin `ref` from `lib`.
std::unique_ptr<Subject> make_subject(const plugin_host::PluginLibrary& lib, const PluginRef& ref);

/// Feeds stream items [begin, end) to an estimator, checking every status
/// and, after each frame, the state and statistics (see estimator.replay).
/// `last_state_ns` carries the monotonicity check across calls; `states`
/// counts valid states produced.
struct ReplayState {
  int64_t last_state_ns = INT64_MIN;
  size_t states = 0;
  size_t frames = 0;
  /// false: only call statuses are checked (bad-input checks leave state
  /// quality to estimator.replay, so that one fault is named once).
  bool check_states = true;
};
void feed_estimator(plugin_host::EstimatorInstance& e, SyntheticStream& s, size_t begin, size_t end, Findings& f,
                    ReplayState& rs, const std::function<void(size_t)>& between = {});
/// Checks the state after the frame at t_ns (finite, unit quaternion, time).
void check_state_after_frame(const plugin_host::EstimatorInstance& e, int64_t t_ns, Findings& f, ReplayState& rs);

/// Drives a policy through a synthetic sequence as the host does (see
/// checks_policy.cpp). With `check_requests`, every requested parameter
/// change is checked against `est`. `log` receives one line per decision,
/// with doubles as bit patterns, for byte-for-byte comparison. Without
/// `do_start` the policy must already be started with est's context.
struct DriveResult {
  std::vector<std::string> log;
  size_t frames = 0, dropped = 0, drops_while_initializing = 0, changes = 0;
};
/// The frame contexts carry the real-time fields of a 3-frame queue whose
/// estimator is slowed ten times from 4 s to 8 s, sent with `context_size`
/// (an older host's: CRVIOS_FRAME_CONTEXT_SIZE_V1).
DriveResult drive_policy(plugin_host::PolicyInstance& p, FakeEstimator est, const Options& options, Findings& f,
                         bool check_requests, const std::function<void(size_t)>& between = {},
                         bool do_start = true, uint32_t context_size = sizeof(crvios_frame_context));

}  // namespace crvios::conformance
