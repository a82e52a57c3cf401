// Readers of the Linux /proc and /sys files the resource monitor uses, split
// from the file access so that they can be tested on crafted text.
#pragma once

#include <crvios/types.h>

#include <cstdint>
#include <optional>
#include <string>

#include "crvios/host/resources/settings.hpp"

namespace crvios::resources {

/// What /proc/cpuinfo says about the CPU.
struct CpuInfo {
  uint32_t processors = 0;               ///< "processor" entries
  std::optional<double> model_ghz;       ///< "model name ... @ 2.40GHz" (nominal clock), highest seen
  std::optional<double> max_cpu_mhz;     ///< highest "cpu MHz" (current clock; a VM reports its nominal one)
  /// The first processor's identity ("model name", x86 "cpu family" and
  /// "model"): a VM can move to another host CPU between runs, and thread
  /// CPU times are only comparable on the same one.
  std::string model_name;
  std::optional<int> family, model;
};
CpuInfo parse_cpuinfo(const std::string& text);

/// Cumulative jiffies of one /proc/stat line: busy = total - (idle + iowait).
struct CpuTimes {
  uint64_t busy = 0;
  uint64_t total = 0;
};
/// The "cpuN" line of /proc/stat text (core = -1: the aggregate "cpu" line);
/// nullopt when the line is absent or malformed.
std::optional<CpuTimes> parse_proc_stat(const std::string& text, int core);
/// Busy percentage of the interval between two readings, 0..100 (0 when no
/// jiffy elapsed).
double usage_percent(const CpuTimes& before, const CpuTimes& after);

/// A cpufreq value file (kHz) as GHz; nullopt when absent or not a number.
std::optional<double> read_khz_file_as_ghz(const std::string& path);

/// The machine's CPU spec: cores from /proc/cpuinfo (else sysconf); nu_max and
/// nu_min from /sys/devices/system/cpu/cpu*/cpufreq/cpuinfo_{max,min}_freq;
/// without cpufreq (many VMs) nu_max from the model name's "@ x GHz", else
/// from the highest "cpu MHz", and nu_min = nu_max (unknown).
crvios_cpu_spec measure_cpu_spec();
/// parse_cpuinfo of this machine's /proc/cpuinfo.
CpuInfo read_cpuinfo();
/// `measured` with the profile's overrides applied.
crvios_cpu_spec apply_override(crvios_cpu_spec measured, const CpuOverride& o);

/// Reads a whole (small, virtual) file; empty when unreadable.
std::string read_text_file(const std::string& path);

}  // namespace crvios::resources
