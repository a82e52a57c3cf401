#include "crvios/host/plugin_host/policy_chain.hpp"

#include <cstring>

#include "crvios/host/error.hpp"
#include "crvios/host/number_text.hpp"

namespace crvios::plugin_host {

namespace {

void append(std::string& list, const char* separator, const std::string& item) {
  list += (list.empty() ? "" : separator) + item;
}

bool counts(int32_t status) { return status >= 0 || status == CRVIOS_ERR_BUFFER_TOO_SMALL; }

}  // namespace

PolicyChain::PolicyChain(ParamTarget& target, std::vector<ChainPolicy*> policies, ChainSink sink)
    : target_(target), policies_(std::move(policies)), sink_(std::move(sink)), params_(target.params()) {
  for (const crvios_param_info& info : params_)
    values_.push_back(target_.get(info.id).value_or(info.default_value));
}

std::optional<double> PolicyChain::value(const std::string& param_id) const {
  for (size_t i = 0; i < params_.size(); ++i)
    if (param_id == params_[i].id) return values_[i];
  return std::nullopt;
}

void PolicyChain::emit(ChainEvent event, const std::string& text) const {
  if (sink_) sink_(event, text);
}

void PolicyChain::policy_error(const ChainPolicy& policy, const char* call, int32_t status) {
  if (stats_.policy_errors++ < kReportedPolicyErrors)
    emit(ChainEvent::PolicyError, "policy " + policy.id() + " " + call + " failed (" + status_name(status) +
                                      "): " + policy.last_error());
}

bool PolicyChain::apply(const std::string& who, const crvios_param_change& change) {
  const std::string id(change.id, strnlen(change.id, sizeof change.id));
  size_t index = params_.size();
  for (size_t i = 0; i < params_.size(); ++i)
    if (id == params_[i].id) index = i;
  if (index < params_.size() && values_[index] == change.value) return false;
  const int32_t rc = target_.set(id, change.value);
  if (rc != CRVIOS_OK) {
    ++stats_.param_changes_refused;
    const std::string why = target_.last_error();
    emit(ChainEvent::ChangeRefused, who + " asked " + id + "=" + number_text(change.value) + ": refused by " +
                                        target_.id() + " (" + status_name(rc) + (why.empty() ? "" : ": " + why) +
                                        ")");
    return false;
  }
  // The estimator may store the value rounded: the policies see what it has.
  if (index < params_.size()) values_[index] = target_.get(id).value_or(change.value);
  ++stats_.param_changes_applied;
  return true;
}

std::vector<PolicyAnswer> PolicyChain::start(const crvios_cpu_spec& cpu, double frame_rate_hz) {
  std::vector<PolicyAnswer> answers;
  for (ChainPolicy* policy : policies_) {
    crvios_policy_context context{};
    context.struct_size = sizeof context;
    context.estimator_param_count = static_cast<uint32_t>(params_.size());
    context.cpu = cpu;
    context.estimator_id = target_.id().c_str();
    context.estimator_params = params_.data();
    context.estimator_values = values_.data();
    context.frame_rate_hz = frame_rate_hz;
    PolicyAnswer answer;
    answer.status = policy->start(context, answer.decision);
    answer.answered = counts(answer.status);
    if (!answer.answered)
      throw PluginError("policy " + policy->id() + " refused to start (" + status_name(answer.status) +
                        "): " + policy->last_error());
    for (const crvios_param_change& change : answer.decision.changes)
      apply("policy " + policy->id() + " (start)", change);
    answers.push_back(std::move(answer));
  }
  return answers;
}

void PolicyChain::add_imu(const crvios_imu_sample& sample) {
  for (ChainPolicy* policy : policies_) {
    const int32_t rc = policy->add_imu(sample);
    if (rc < 0) policy_error(*policy, "add_imu", rc);
  }
}

void PolicyChain::add_resource(const crvios_resource_sample& sample) {
  for (ChainPolicy* policy : policies_) {
    const int32_t rc = policy->add_resource(sample);
    if (rc < 0) policy_error(*policy, "add_resource", rc);
  }
}

ChainDecision PolicyChain::decide(const ChainFrame& frame) {
  ChainDecision out;
  out.frame = frame;
  out.kappa_f = kappa_f_;
  out.kappa_p = kappa_p_;
  crvios_frame_context context{};
  context.struct_size = frame.context_size;
  context.estimator_status = frame.estimator_status;
  context.t_ns = frame.t_ns;
  context.frame_index = frame.frame_index;
  context.frames_since_drop = kappa_f_;
  context.frames_since_param_change = kappa_p_;
  context.estimator_param_count = static_cast<uint32_t>(params_.size());
  context.estimator_values = values_.data();
  context.last_frame_cpu_ns = frame.last_frame_cpu_ns;
  if (frame.context_size >= CRVIOS_FRAME_CONTEXT_SIZE_V2) {
    context.frames_waiting = frame.frames_waiting;
    context.queue_capacity = frame.queue_capacity;
    context.last_pose_latency_ns = frame.last_pose_latency_ns;
    context.frame_period_ns = frame.frame_period_ns;
    context.last_frame_busy_ns = frame.last_frame_busy_ns;
  }
  if (frame.context_size >= CRVIOS_FRAME_CONTEXT_SIZE_V3) context.last_frame_pose_cpu_ns = frame.last_frame_pose_cpu_ns;

  // Every policy decides before anything is applied, on the same context.
  bool requested = false;
  for (ChainPolicy* policy : policies_) {
    PolicyAnswer answer;
    answer.status = policy->decide(context, answer.decision);
    answer.answered = counts(answer.status);
    if (!answer.answered) {
      policy_error(*policy, "decide", answer.status);
    } else {
      if (answer.status == CRVIOS_ERR_BUFFER_TOO_SMALL)
        emit(ChainEvent::BufferTooSmall, "policy " + policy->id() + " wanted more than the host's buffers");
      for (const crvios_diagnostic& d : answer.decision.diagnostics)
        append(out.diagnostics, ";", policy->id() + "." + d.key + "=" + number_text(d.value));
      if (answer.decision.drop && out.dropped_by.empty())
        out.dropped_by = policy->id() + (answer.decision.reason.empty() ? "" : ": " + answer.decision.reason);
      requested = requested || !answer.decision.changes.empty();
    }
    out.answers.push_back(std::move(answer));
  }
  out.drop = !out.dropped_by.empty();
  if (out.drop && frame.estimator_status == CRVIOS_TRACKING_INITIALIZING) {
    out.drop = false;
    out.drop_refused = true;
    ++stats_.drops_refused_initializing;
    out.reason = "drop refused while initializing (" + out.dropped_by + ")";
  }
  if (out.drop) {
    // Algorithm 1 returns on a drop: nothing of this frame is applied.
    out.reason = out.dropped_by;
    return out;
  }
  out.update = requested;
  for (size_t k = 0; k < policies_.size(); ++k) {
    const PolicyAnswer& answer = out.answers[k];
    if (!answer.answered) continue;
    bool changed = false;
    for (const crvios_param_change& change : answer.decision.changes)
      if (apply("policy " + policies_[k]->id(), change)) {
        ++out.changes_applied;
        append(out.changes, ";", std::string(change.id) + "=" + number_text(change.value));
        changed = true;
      }
    if (changed) append(out.reason, "; ", policies_[k]->id() + ": " + answer.decision.reason);
  }
  return out;
}

void PolicyChain::finish(const ChainDecision& decision, FrameFate fate) {
  crvios_frame_outcome outcome{};
  outcome.struct_size = sizeof outcome;
  outcome.processed = fate == FrameFate::Processed || fate == FrameFate::Refused ? 1u : 0u;
  outcome.t_ns = decision.frame.t_ns;
  outcome.frame_index = decision.frame.frame_index;
  outcome.changes_applied = decision.changes_applied;
  for (ChainPolicy* policy : policies_) {
    const int32_t rc = policy->frame_done(outcome);
    if (rc < 0) policy_error(*policy, "frame_done", rc);
  }
  if (decision.drop) kappa_f_ = 0;
  if (decision.update) kappa_p_ = 0;
  if (fate == FrameFate::Processed) {
    ++kappa_f_;
    ++kappa_p_;
  }
}

}  // namespace crvios::plugin_host
