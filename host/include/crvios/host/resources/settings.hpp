// How a run reads (or emulates) computing resources: the "resources" section
// of a profile. Parsed and validated by parse_resource_settings (owned by the
// resources module); consumed by ResourceMonitor (monitor.hpp).
//
// JSON form (every key optional; unknown keys are errors):
//   "resources": {
//     "mode": "proc" | "scripted" | "virtual",          default "proc"
//     "sample_period_s": 1.0,                            > 0
//     "core": 1,                                         core the estimator thread is pinned to; -1 = none
//     "cpu": {"cores": 2, "freq_max_ghz": 1.7, "freq_min_ghz": 0.8},
//                                                        overrides of the measured spec (emulated board)
//     "scripted": [[t_s, chi_percent], ...],             mode scripted: piecewise-constant chi(t),
//                                                        t in s from the sequence start, increasing
//     "virtual": {"reference_freq_ghz": 3.0,             this machine's speed to scale from (default: measured)
//                 "external_load": [[t_s, percent], ...]},  scripted load of other processes on the core
//     "stress": {"start_s": 10, "period_s": 30, "duration_s": 8,   periodic artificial load on all cores
//                "load_percent": 100, "method": "threads" | "stress-ng"}
//   }
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace crvios::resources {

enum class Mode { Proc, Scripted, Virtual };

/// A piecewise-constant function of sequence time: value of the last point
/// whose time is <= t (the first point's value before it).
struct TimeTable {
  std::vector<std::pair<double, double>> points;  ///< (t_s, value), t increasing
  double at(double t_s) const;
};

struct CpuOverride {
  std::optional<uint32_t> cores;
  std::optional<double> freq_max_ghz;
  std::optional<double> freq_min_ghz;
};

struct StressSettings {
  bool enabled = false;
  double start_s = 0;
  double period_s = 0;
  double duration_s = 0;
  double load_percent = 100;
  /// "threads" (own busy threads), "stress-ng", or "emulated" (mode virtual
  /// only: the load exists only on the emulated board, this machine is not
  /// loaded, so the experiment does not depend on what else runs here).
  std::string method = "threads";
  /// True while sequence time t_s lies inside a stress window.
  bool active_at(double t_s) const;
};

struct ResourceSettings {
  Mode mode = Mode::Proc;
  double sample_period_s = 1.0;
  int core = -1;
  CpuOverride cpu;
  TimeTable scripted;       ///< mode Scripted
  std::optional<double> reference_freq_ghz;  ///< mode Virtual
  /// Mode Virtual: the emulated core's instructions per clock relative to this
  /// machine's (e.g. about 0.5 for a Cortex-A72 against a current x86 core).
  double relative_ipc = 1.0;
  TimeTable external_load;  ///< mode Virtual: load of other processes on the core, percent
  StressSettings stress;
};

/// Parses and validates the "resources" object found at JSON path
/// `json_path` (e.g. "/resources") of profile `file`. Throws
/// crvios::InputError naming file, the JSON path of the offending key, what
/// was expected and what was found.
ResourceSettings parse_resource_settings(const nlohmann::json& j, const std::string& file,
                                         const std::string& json_path);

}  // namespace crvios::resources
