// external_cpu_guard: a small policy built outside the crvios tree with the
// installed C++ SDK. It drops a frame when the last reported core usage is
// above `guard.max_core_usage` percent, but never two frames in a row
// closer than `guard.min_gap` processed frames. An example of the SDK, not
// one of the paper's policies.
#include <crvios/sdk/plugin.hpp>

#include <cstdio>

namespace {

class CpuGuard : public crvios::sdk::Policy {
 public:
  explicit CpuGuard(const crvios_policy_config& config) : Policy(config) {
    if (std::string(config.config_json) != "{}") throw crvios::sdk::ConfigError("external_cpu_guard takes config {}");
    max_usage_ = declare_param({"guard.max_core_usage", "core usage above which frames drop", "%", 10, 100, 90,
                                false, true});
    min_gap_ = declare_param({"guard.min_gap", "processed frames between drops", "frames", 1, 50, 3, true, true});
  }
  int32_t on_start(const crvios_policy_context&, crvios_decision&) override { return CRVIOS_OK; }
  int32_t on_resource(const crvios_resource_sample& s) override {
    usage_ = s.core_usage_percent;
    return CRVIOS_OK;
  }
  int32_t on_decide(const crvios_frame_context& frame, crvios_decision& out) override {
    out.drop = 0;
    out.change_count = 0;
    out.diagnostic_count = 0;
    out.reason[0] = '\0';
    crvios::sdk::add_diagnostic(out, "chi", usage_);
    if (frame.estimator_status == CRVIOS_TRACKING_INITIALIZING) return CRVIOS_OK;
    if (usage_ > param(max_usage_) && frame.frames_since_drop >= param(min_gap_)) {
      out.drop = 1;
      char why[96];
      std::snprintf(why, sizeof why, "core usage %.1f%% above %.1f%%", usage_, param(max_usage_));
      crvios::sdk::set_reason(out, why);
    }
    return CRVIOS_OK;
  }

 private:
  size_t max_usage_ = 0, min_gap_ = 0;
  double usage_ = 0;
};

}  // namespace

CRVIOS_LIBRARY(crvios::sdk::policy_entry<CpuGuard>({"external_cpu_guard", "CPU guard (external example)", "0.1.0",
                                                    "example vendor",
                                                    "Drops frames while the estimator's core is busier than a "
                                                    "threshold. Built out of tree against the installed package."}))
