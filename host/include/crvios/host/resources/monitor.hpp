// Resource monitor: the CPU specification (mu, nu_max, nu_min) and the core
// usage chi of the estimator's core, sampled every sample_period_s of
// sequence time, from the real machine (proc), a script (scripted) or an
// emulated slower CPU (virtual). Also starts/stops periodic artificial stress.
#pragma once

#include <crvios/types.h>

#include <cstdint>
#include <memory>
#include <optional>

#include "crvios/host/resources/settings.hpp"

namespace crvios::resources {

class ResourceMonitor {
 public:
  virtual ~ResourceMonitor() = default;

  /// Creates the monitor of the configured mode.
  static std::unique_ptr<ResourceMonitor> create(const ResourceSettings& settings);

  /// CPU spec: measured from /proc/cpuinfo and /sys/devices/system/cpu/*/cpufreq,
  /// with the profile's overrides applied.
  virtual crvios_cpu_spec cpu_spec() const = 0;

  /// Pins the calling thread to the configured core (no-op when core = -1).
  /// Returns false (and leaves the thread unpinned) if the OS refuses.
  virtual bool pin_current_thread() = 0;

  /// Called by the player after every frame (processed or not) with the
  /// sequence time and the estimator thread's CPU time spent on that frame
  /// (0 when dropped). Returns a sample when one is due (first at the first
  /// call, then every sample_period_s of sequence time), else nullopt.
  /// Also switches artificial stress on/off at its window edges.
  /// Sequence time origin: the t_ns of the first call (scripted tables,
  /// external load and stress windows count seconds from there).
  /// core_index of a sample is UINT32_MAX when no core is pinned (core = -1;
  /// chi is then the mean over all cores in mode proc).
  /// Mode proc: due by sequence time, measured over the wall time elapsed
  /// since the previous sample (the first: since create()).
  virtual std::optional<crvios_resource_sample> poll(int64_t t_ns, int64_t frame_cpu_ns) = 0;

  /// True while a stress window is active (for the run log).
  virtual bool stress_active() const = 0;

  /// Wall time the monitored CPU needs for a frame that cost `frame_cpu_ns`
  /// of estimator-thread CPU on this machine. Mode virtual: the emulated
  /// board's time, frame_cpu_ns x scale / (1 - load/100), load = the
  /// external load plus the stress load at the latest poll (capped at 95 %),
  /// i.e. the estimator gets what the others leave of its core. The
  /// real-time player holds the estimator thread (sleeping, no CPU) until
  /// that time has passed, so frames are lost to lag as on the emulated
  /// board, not as on this faster machine. Other modes: frame_cpu_ns (the
  /// real machine is its own timing).
  virtual int64_t emulated_frame_wall_ns(int64_t frame_cpu_ns) const { return frame_cpu_ns; }

  /// Mode virtual: the factor from this machine's estimator CPU time to the
  /// emulated board's, reference clock / (emulated nu_max x relative_ipc),
  /// and the reference clock (GHz) it used. nullopt in the other modes.
  virtual std::optional<double> virtual_scale() const { return std::nullopt; }
  virtual std::optional<double> virtual_reference_ghz() const { return std::nullopt; }
};

}  // namespace crvios::resources
