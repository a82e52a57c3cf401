// The policy chain: how the host composes the policies of a profile, frame
// by frame, after Algorithm 1 of the CRVIOS paper. It is the one place of
// these rules: the player, the conformance suite and the policy tests drive
// policies through it (policies/README.md: the composition and where it
// still deviates from Algorithm 1, and why).
//
// At each incoming frame (decide, then finish once the caller has handled
// the frame):
//   1. every policy's decide, in order, all on the same frame context (the
//      values and counters from before this frame);
//   2. the frame is dropped if any policy drops it, except while the
//      estimator is CRVIOS_TRACKING_INITIALIZING (the drop is refused, noted);
//   3. a dropped frame applies no parameter change (Algorithm 1 returns on a
//      drop); otherwise the requested changes are applied in policy order
//      through the ParamTarget (a refused change is reported, not fatal; a
//      change to the current value is not sent);
//   4. finish: frame_done to every policy with the outcome, then the counters.
// The counters, as decide sees them (0 at the start; changes at start do not
// touch them), are Algorithm 1's:
//   kappa_f: processed frames since the last drop. A drop sets it to 0
//            (the "kappa_f <- 0; return" of both drop branches); a processed
//            frame adds 1 (the "Increment kappa_f, kappa_p" closing the loop).
//   kappa_p: processed frames since the last parameter update. A frame that
//            is not dropped and on which a policy requests a change (even to
//            the current value: its UpdateIterations/UpdateFeatures ran)
//            sets it to 0 (the ELSIF branch's "kappa_p <- 0"); then, as for
//            every processed frame, it adds 1. The frame after an update
//            thus sees 1, and a drop leaves kappa_p as it was.
//   Frames lost before the chain (real-time queue) and frames the estimator
//   did not process add nothing.
//
// Why abstract policies and an abstract target: the chain is the rules, not
// the plugin plumbing. The host drives dlopen'ed instances through the
// adapters below (InstancePolicy, EstimatorTarget); the policy tests drive
// the policies' logic classes and a table of fake parameters through theirs,
// and the conformance suite a fake estimator that checks every request; all
// three then get the same composition and counters.
// Threading: none; the caller serializes calls, as for the instances.
#pragma once

#include <crvios/crvios.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "crvios/host/plugin_host/instances.hpp"

namespace crvios::plugin_host {

/// One policy as the chain drives it. Methods mirror policy.h and return its
/// status codes.
class ChainPolicy {
 public:
  virtual ~ChainPolicy() = default;
  virtual const std::string& id() const = 0;  ///< for logs ("p0", a plugin id)
  virtual int32_t start(const crvios_policy_context& context, Decision& initial) = 0;
  virtual int32_t add_imu(const crvios_imu_sample& sample) = 0;
  virtual int32_t add_resource(const crvios_resource_sample& sample) = 0;
  virtual int32_t decide(const crvios_frame_context& frame, Decision& out) = 0;
  virtual int32_t frame_done(const crvios_frame_outcome& outcome) = 0;
  virtual std::string last_error() const = 0;
};

/// The parameters the chain adapts: the estimator's.
class ParamTarget {
 public:
  virtual ~ParamTarget() = default;
  virtual const std::string& id() const = 0;  ///< the estimator id given to policies
  virtual std::vector<crvios_param_info> params() const = 0;
  virtual std::optional<double> get(const std::string& param_id) const = 0;
  /// CRVIOS_OK, or the status of the refusal (last_error says why).
  virtual int32_t set(const std::string& param_id, double value) = 0;
  virtual std::string last_error() const = 0;
};

/// A PolicyInstance in the chain (not owned).
class InstancePolicy final : public ChainPolicy {
 public:
  explicit InstancePolicy(PolicyInstance& policy) : p_(&policy) {}
  const std::string& id() const override { return p_->plugin_id(); }
  int32_t start(const crvios_policy_context& context, Decision& initial) override {
    return p_->start(context, initial);
  }
  int32_t add_imu(const crvios_imu_sample& sample) override { return p_->add_imu(sample); }
  int32_t add_resource(const crvios_resource_sample& sample) override { return p_->add_resource(sample); }
  int32_t decide(const crvios_frame_context& frame, Decision& out) override { return p_->decide(frame, out); }
  int32_t frame_done(const crvios_frame_outcome& outcome) override { return p_->frame_done(outcome); }
  std::string last_error() const override { return p_->last_error(); }

 private:
  PolicyInstance* p_;
};

/// An EstimatorInstance's parameters as the chain's target (not owned).
class EstimatorTarget final : public ParamTarget {
 public:
  explicit EstimatorTarget(EstimatorInstance& estimator) : e_(&estimator) {}
  const std::string& id() const override { return e_->plugin_id(); }
  std::vector<crvios_param_info> params() const override { return e_->params(); }
  std::optional<double> get(const std::string& param_id) const override { return e_->param(param_id); }
  int32_t set(const std::string& param_id, double value) override { return e_->set_param(param_id, value); }
  std::string last_error() const override { return e_->last_error(); }

 private:
  EstimatorInstance* e_;
};

/// What the caller knows of the frame to decide on.
struct ChainFrame {
  int64_t t_ns = 0;
  uint64_t frame_index = 0;  ///< among all incoming frames (lost ones count)
  uint32_t estimator_status = CRVIOS_TRACKING_INITIALIZING;  ///< after the previous processed frame
  int64_t last_frame_cpu_ns = -1;  ///< CPU time of the last processed frame, -1 if none
  /// The real-time fields of crvios_frame_context (policy.h), on the
  /// player's clock; capacity 0 offline.
  uint32_t frames_waiting = 0;
  uint32_t queue_capacity = 0;
  int64_t last_pose_latency_ns = -1;
  int64_t frame_period_ns = 0;
  int64_t last_frame_busy_ns = -1;
  /// CPU of the last processed frame up to its pose (its front-end when the
  /// estimator gave the pose before its back-end work); -1 if none.
  int64_t last_frame_pose_cpu_ns = -1;
  /// The struct_size the context is sent with: the full size, or an older
  /// host's (CRVIOS_FRAME_CONTEXT_SIZE_V1, _V2) to check a policy still decides.
  uint32_t context_size = sizeof(crvios_frame_context);
};

/// One policy's answer at start or for a frame.
struct PolicyAnswer {
  int32_t status = CRVIOS_OK;
  /// The answer counts (status >= 0 or CRVIOS_ERR_BUFFER_TOO_SMALL); a
  /// policy whose call failed neither drops nor changes anything.
  bool answered = false;
  Decision decision;  ///< what the policy filled in, also when it failed
};

/// What the chain made of one frame's answers.
struct ChainDecision {
  ChainFrame frame;
  uint32_t kappa_f = 0, kappa_p = 0;  ///< as given to decide
  std::vector<PolicyAnswer> answers;  ///< policy order
  bool drop = false;
  bool drop_refused = false;  ///< a policy asked to drop while the estimator initialized
  std::string dropped_by;     ///< "<policy>: <its reason>" of the first policy asking to drop
  /// Not dropped and some answering policy requested a change: Algorithm 1's
  /// update branch ran, kappa_p restarts.
  bool update = false;
  uint32_t changes_applied = 0;
  std::string changes;      ///< applied: "id=value;id=value"
  std::string reason;       ///< for the log: the drop, a refused drop, why the applied changes were asked
  std::string diagnostics;  ///< "policy.key=value;..."
};

/// What happened to a frame the chain decided on.
enum class FrameFate {
  Processed,     ///< given to the estimator, accepted
  Dropped,       ///< the chain dropped it
  Refused,       ///< given to the estimator, which returned an error (policies see it processed)
  NotGiven,      ///< not dropped but never given to the estimator (its images could not be loaded)
};

struct ChainStats {
  size_t param_changes_applied = 0;
  size_t param_changes_refused = 0;
  size_t policy_errors = 0;
  size_t drops_refused_initializing = 0;
};

/// Non-fatal events, as text for the log.
enum class ChainEvent {
  PolicyError,     ///< a policy call failed (the first 20 are reported)
  BufferTooSmall,  ///< a policy wanted more than the host's buffers
  ChangeRefused,   ///< the target refused a requested change
};
using ChainSink = std::function<void(ChainEvent event, const std::string& text)>;

class PolicyChain {
 public:
  static constexpr size_t kReportedPolicyErrors = 20;

  /// Reads the target's parameters and current values. Nothing is owned;
  /// `policies` in profile order.
  PolicyChain(ParamTarget& target, std::vector<ChainPolicy*> policies, ChainSink sink = {});

  /// Starts the policies in order, each seeing the values the previous ones
  /// set: their initial requests are applied at once (before-start
  /// parameters included). Throws crvios::PluginError when a policy refuses
  /// to start. Returns the initial answers.
  std::vector<PolicyAnswer> start(const crvios_cpu_spec& cpu, double frame_rate_hz);

  void add_imu(const crvios_imu_sample& sample);
  void add_resource(const crvios_resource_sample& sample);

  /// Steps 1-3: asks every policy, drops or applies the changes.
  ChainDecision decide(const ChainFrame& frame);
  /// Step 4: frame_done to every policy and the counters. `fate` must be
  /// Dropped exactly when decision.drop.
  void finish(const ChainDecision& decision, FrameFate fate);

  const std::vector<crvios_param_info>& params() const { return params_; }
  /// Current values, order of params().
  const std::vector<double>& values() const { return values_; }
  std::optional<double> value(const std::string& param_id) const;
  uint32_t kappa_f() const { return kappa_f_; }
  uint32_t kappa_p() const { return kappa_p_; }
  const ChainStats& stats() const { return stats_; }

 private:
  /// Applies one requested change; true when the value changed.
  bool apply(const std::string& who, const crvios_param_change& change);
  void policy_error(const ChainPolicy& policy, const char* call, int32_t status);
  void emit(ChainEvent event, const std::string& text) const;

  ParamTarget& target_;
  std::vector<ChainPolicy*> policies_;
  ChainSink sink_;
  std::vector<crvios_param_info> params_;
  std::vector<double> values_;
  uint32_t kappa_f_ = 0, kappa_p_ = 0;
  ChainStats stats_;
};

}  // namespace crvios::plugin_host
