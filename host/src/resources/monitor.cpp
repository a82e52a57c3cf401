// The three resource monitors. They share the sampling schedule (due every
// sample_period_s of sequence time, counted from the first poll), thread
// pinning and the stress windows; they differ in where chi comes from.
#include "crvios/host/resources/monitor.hpp"

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>

#include "crvios/host/resources/procfs.hpp"
#include "stress.hpp"

#include <crvios/core/time/cpu_clock.hpp>

namespace crvios::resources {

namespace {

int64_t monotonic_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// The process's own CPU time over wall time, between two calls of sample().
class ProcessUsage {
 public:
  ProcessUsage() : cpu_(core::process_cpu_ns()), wall_(monotonic_ns()) {}
  double sample() {
    const int64_t cpu = core::process_cpu_ns(), wall = monotonic_ns();
    const double pct = wall > wall_ ? 100.0 * static_cast<double>(cpu - cpu_) / static_cast<double>(wall - wall_) : 0.0;
    cpu_ = cpu;
    wall_ = wall;
    return pct;
  }

 private:
  int64_t cpu_, wall_;
};

class MonitorBase : public ResourceMonitor {
 public:
  explicit MonitorBase(const ResourceSettings& s)
      : settings_(s), measured_(measure_cpu_spec()), spec_(apply_override(measured_, s.cpu)) {
    period_ns_ = std::max<int64_t>(1, std::llround(s.sample_period_s * 1e9));
    if (s.stress.enabled && s.stress.method != "emulated") {
      // Stress loads the real machine's cores, whatever board is emulated.
      const long n = sysconf(_SC_NPROCESSORS_ONLN);
      stress_ = std::make_unique<StressLoad>(s.stress.method, s.stress.load_percent,
                                             static_cast<unsigned>(std::max(1L, n)));
    }
  }

  crvios_cpu_spec cpu_spec() const override { return spec_; }

  bool pin_current_thread() override {
    if (settings_.core < 0) return true;
    const long configured = sysconf(_SC_NPROCESSORS_CONF);
    if (settings_.core >= configured || settings_.core >= CPU_SETSIZE) {
      std::cerr << "crvios: warning: resources.core " << settings_.core << " does not exist on this machine ("
                << configured << " cores); the estimator thread is not pinned\n";
      return false;
    }
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(settings_.core, &set);
    if (pthread_setaffinity_np(pthread_self(), sizeof set, &set) != 0) {
      std::cerr << "crvios: warning: the OS refused to pin the estimator thread to core " << settings_.core << "\n";
      return false;
    }
    return true;
  }

  std::optional<crvios_resource_sample> poll(int64_t t_ns, int64_t frame_cpu_ns) override {
    if (!t0_ns_) {
      t0_ns_ = t_ns;
      next_due_ns_ = t_ns;
    }
    const double t_s = static_cast<double>(t_ns - *t0_ns_) * 1e-9;
    last_t_s_ = t_s;
    update_stress(t_s);
    on_frame(t_s, std::max<int64_t>(0, frame_cpu_ns));
    if (t_ns < next_due_ns_) return std::nullopt;
    // The next sample is due at the next multiple of the period after t, so a
    // gap in the data does not produce a burst of samples.
    const int64_t since = t_ns - *t0_ns_;
    next_due_ns_ = *t0_ns_ + (since / period_ns_ + 1) * period_ns_;
    crvios_resource_sample s{};
    s.struct_size = sizeof s;
    s.core_index = settings_.core >= 0 ? static_cast<uint32_t>(settings_.core) : UINT32_MAX;
    s.t_ns = t_ns;
    measure(t_ns, t_s, s);
    s.core_usage_percent = std::clamp(s.core_usage_percent, 0.0, 100.0);
    return s;
  }

  bool stress_active() const override { return stress_window_; }

 protected:
  virtual void on_frame(double /*t_s*/, int64_t /*frame_cpu_ns*/) {}
  virtual void measure(int64_t t_ns, double t_s, crvios_resource_sample& out) = 0;
  double last_t_s() const { return last_t_s_; }

  ResourceSettings settings_;
  crvios_cpu_spec measured_;
  crvios_cpu_spec spec_;

 private:
  void update_stress(double t_s) {
    stress_window_ = settings_.stress.active_at(t_s);
    if (!stress_) return;
    if (stress_window_ && !stress_->running()) {
      const StressSettings& st = settings_.stress;
      const double into = st.period_s > 0 ? std::fmod(t_s - st.start_s, st.period_s) : t_s - st.start_s;
      stress_->start(st.duration_s - into);
    } else if (!stress_window_ && stress_->running()) {
      stress_->stop();
    }
  }

  int64_t period_ns_ = 1000000000;
  double last_t_s_ = 0;
  std::optional<int64_t> t0_ns_;
  int64_t next_due_ns_ = 0;
  bool stress_window_ = false;
  std::unique_ptr<StressLoad> stress_;
};

/// The real machine. Samples are due by sequence time but measured over the
/// wall time since the previous sample (in the offline player a "second" of
/// sequence may take more or less than a wall second).
class ProcMonitor : public MonitorBase {
 public:
  explicit ProcMonitor(const ResourceSettings& s) : MonitorBase(s) {
    if (auto t = read()) last_ = *t;
    else warn_unreadable();
  }

 protected:
  void measure(int64_t, double, crvios_resource_sample& out) override {
    if (const auto now = read()) {
      out.core_usage_percent = usage_percent(last_, *now);
      last_ = *now;
    } else {
      warn_unreadable();
    }
    out.process_usage_percent = process_.sample();
  }

 private:
  std::optional<CpuTimes> read() const { return parse_proc_stat(read_text_file("/proc/stat"), settings_.core); }
  void warn_unreadable() {
    if (warned_) return;
    warned_ = true;
    std::cerr << "crvios: warning: /proc/stat has no line for "
              << (settings_.core < 0 ? std::string("cpu") : "cpu" + std::to_string(settings_.core))
              << "; core usage reads 0\n";
  }
  CpuTimes last_;
  ProcessUsage process_;
  bool warned_ = false;
};

/// chi(t) from the profile's table, for deterministic policy tests.
class ScriptedMonitor : public MonitorBase {
 public:
  using MonitorBase::MonitorBase;

 protected:
  void measure(int64_t, double t_s, crvios_resource_sample& out) override {
    out.core_usage_percent = settings_.scripted.at(t_s);
    out.process_usage_percent = process_.sample();
  }

 private:
  ProcessUsage process_;
};

/// An emulated slower board: chi is the busy fraction of the emulated core
/// over the sample interval (sequence time), i.e. the estimator's CPU time
/// on this machine scaled by reference_freq / (emulated nu_max x
/// relative_ipc), plus the time-average of the others' load (the scripted
/// external load and the stress load during a stress window) over the same
/// interval. Deterministic for the same inputs.
class VirtualMonitor : public MonitorBase {
 public:
  explicit VirtualMonitor(const ResourceSettings& s) : MonitorBase(s) {
    const double reference = s.reference_freq_ghz.value_or(measured_.freq_max_ghz);
    reference_ghz_ = reference;
    if (reference > 0 && spec_.freq_max_ghz > 0) {
      scale_ = reference / (spec_.freq_max_ghz * s.relative_ipc);
    } else {
      std::cerr << "crvios: warning: resources mode virtual: the CPU clock is unknown; "
                   "set resources.virtual.reference_freq_ghz and resources.cpu.freq_max_ghz. Using scale 1\n";
    }
  }
  double scale() const { return scale_; }
  std::optional<double> virtual_scale() const override { return scale_; }
  std::optional<double> virtual_reference_ghz() const override { return reference_ghz_; }

  int64_t emulated_frame_wall_ns(int64_t frame_cpu_ns) const override {
    const double others = std::clamp(others_load(last_t_s()), 0.0, 95.0);
    return std::llround(static_cast<double>(std::max<int64_t>(0, frame_cpu_ns)) * scale_ / (1.0 - others / 100.0));
  }

 protected:
  void on_frame(double t_s, int64_t frame_cpu_ns) override {
    cpu_ns_ += frame_cpu_ns;
    // The others' load integrated at the frame rate, so that a sample whose
    // interval a stress window only partly covers reads the covered part,
    // as /proc/stat would, and not all or nothing.
    if (t_s > prev_t_s_) others_integral_ += others_load(prev_t_s_) * (t_s - prev_t_s_);
    prev_t_s_ = std::max(prev_t_s_, t_s);
  }
  void measure(int64_t t_ns, double t_s, crvios_resource_sample& out) override {
    // The first sample covers no interval yet: only the load of others now.
    const int64_t elapsed = last_t_ns_ ? t_ns - *last_t_ns_ : 0;
    const double elapsed_s = static_cast<double>(elapsed) * 1e-9;
    const double estimator =
        elapsed > 0 ? 100.0 * scale_ * static_cast<double>(cpu_ns_) / static_cast<double>(elapsed) : 0.0;
    const double others = elapsed > 0 ? others_integral_ / elapsed_s : others_load(t_s);
    out.core_usage_percent = estimator + others;
    out.process_usage_percent = estimator;
    cpu_ns_ = 0;
    others_integral_ = 0;
    last_t_ns_ = t_ns;
  }

 private:
  /// The others' share of the emulated core at sequence time t_s, percent.
  double others_load(double t_s) const {
    const double stress = settings_.stress.enabled && settings_.stress.active_at(t_s) ? settings_.stress.load_percent : 0.0;
    return settings_.external_load.at(t_s) + stress;
  }

  double scale_ = 1.0;
  double reference_ghz_ = 0.0;
  int64_t cpu_ns_ = 0;
  double others_integral_ = 0;  ///< percent x seconds since the last sample
  double prev_t_s_ = 0;
  std::optional<int64_t> last_t_ns_;
};

}  // namespace

std::unique_ptr<ResourceMonitor> ResourceMonitor::create(const ResourceSettings& settings) {
  switch (settings.mode) {
    case Mode::Scripted:
      return std::make_unique<ScriptedMonitor>(settings);
    case Mode::Virtual:
      return std::make_unique<VirtualMonitor>(settings);
    case Mode::Proc:
      break;
  }
  return std::make_unique<ProcMonitor>(settings);
}

}  // namespace crvios::resources
