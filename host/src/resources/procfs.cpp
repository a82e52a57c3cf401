#include "crvios/host/resources/procfs.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

namespace crvios::resources {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

/// Parses a whole decimal number; nullopt on trailing garbage.
std::optional<double> to_number(const std::string& s) {
  const std::string t = trim(s);
  if (t.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end == t.c_str() || *end != '\0') return std::nullopt;
  return v;
}

/// "Intel(R) Core(TM) i3-4010U CPU @ 1.70GHz" -> 1.7; also "MHz".
std::optional<double> model_clock_ghz(const std::string& model) {
  const auto at = model.rfind('@');
  if (at == std::string::npos) return std::nullopt;
  std::string rest = trim(model.substr(at + 1));
  double scale = 0;
  for (const auto& [suffix, factor] : {std::pair<const char*, double>{"GHz", 1.0}, {"MHz", 1e-3}}) {
    const std::string suf = suffix;
    if (rest.size() > suf.size() && rest.compare(rest.size() - suf.size(), suf.size(), suf) == 0) {
      rest = rest.substr(0, rest.size() - suf.size());
      scale = factor;
      break;
    }
  }
  if (scale == 0) return std::nullopt;
  const auto v = to_number(rest);
  if (!v || !(*v > 0)) return std::nullopt;
  return *v * scale;
}

}  // namespace

CpuInfo parse_cpuinfo(const std::string& text) {
  CpuInfo info;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = trim(line.substr(0, colon));
    const std::string value = trim(line.substr(colon + 1));
    if (key == "processor") {
      ++info.processors;
    } else if (key == "model name") {
      if (info.model_name.empty()) info.model_name = value;
      if (const auto g = model_clock_ghz(value)) info.model_ghz = std::max(info.model_ghz.value_or(0.0), *g);
    } else if (key == "cpu family" || key == "model") {
      std::optional<int>& field = key == "model" ? info.model : info.family;
      if (const auto v = to_number(value); !field && v && *v >= 0 && *v < 1e6) field = static_cast<int>(*v);
    } else if (key == "cpu MHz") {
      if (const auto m = to_number(value); m && *m > 0) info.max_cpu_mhz = std::max(info.max_cpu_mhz.value_or(0.0), *m);
    }
  }
  return info;
}

std::optional<CpuTimes> parse_proc_stat(const std::string& text, int core) {
  const std::string want = core < 0 ? "cpu" : "cpu" + std::to_string(core);
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string name;
    fields >> name;
    if (name != want) continue;
    // user nice system idle iowait irq softirq steal [guest guest_nice]; guest
    // time is already counted in user/nice, so it is not added again.
    std::vector<uint64_t> v;
    uint64_t x = 0;
    while (v.size() < 8 && fields >> x) v.push_back(x);
    if (v.size() < 4) return std::nullopt;
    v.resize(8, 0);
    CpuTimes t;
    for (uint64_t f : v) t.total += f;
    t.busy = t.total - (v[3] + v[4]);
    return t;
  }
  return std::nullopt;
}

double usage_percent(const CpuTimes& before, const CpuTimes& after) {
  if (after.total <= before.total || after.busy < before.busy) return 0.0;
  const double pct = 100.0 * static_cast<double>(after.busy - before.busy) /
                     static_cast<double>(after.total - before.total);
  return std::clamp(pct, 0.0, 100.0);
}

std::string read_text_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) return "";
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

std::optional<double> read_khz_file_as_ghz(const std::string& path) {
  const auto v = to_number(read_text_file(path));
  if (!v || !(*v > 0)) return std::nullopt;
  return *v * 1e-6;
}

CpuInfo read_cpuinfo() { return parse_cpuinfo(read_text_file("/proc/cpuinfo")); }

crvios_cpu_spec measure_cpu_spec() {
  crvios_cpu_spec spec{};
  spec.struct_size = sizeof spec;
  const CpuInfo info = read_cpuinfo();
  const long online = sysconf(_SC_NPROCESSORS_ONLN);
  spec.cores = info.processors > 0 ? info.processors : static_cast<uint32_t>(std::max(1L, online));

  std::optional<double> fmax, fmin;
  for (uint32_t c = 0; c < spec.cores; ++c) {
    const std::string dir = "/sys/devices/system/cpu/cpu" + std::to_string(c) + "/cpufreq/";
    if (const auto hi = read_khz_file_as_ghz(dir + "cpuinfo_max_freq")) fmax = std::max(fmax.value_or(0.0), *hi);
    if (const auto lo = read_khz_file_as_ghz(dir + "cpuinfo_min_freq")) fmin = std::min(fmin.value_or(1e9), *lo);
  }
  if (!fmax) {
    if (info.model_ghz) fmax = info.model_ghz;
    else if (info.max_cpu_mhz) fmax = *info.max_cpu_mhz * 1e-3;
  }
  spec.freq_max_ghz = fmax.value_or(0.0);
  spec.freq_min_ghz = fmin && fmax && *fmin <= *fmax ? *fmin : spec.freq_max_ghz;
  return spec;
}

crvios_cpu_spec apply_override(crvios_cpu_spec measured, const CpuOverride& o) {
  if (o.cores) measured.cores = *o.cores;
  if (o.freq_max_ghz) measured.freq_max_ghz = *o.freq_max_ghz;
  if (o.freq_min_ghz) measured.freq_min_ghz = *o.freq_min_ghz;
  // An emulated board given only nu_max: its nu_min is unknown, so it
  // follows nu_max rather than keeping this machine's (possibly higher) value.
  if (o.freq_max_ghz && !o.freq_min_ghz && measured.freq_min_ghz > measured.freq_max_ghz)
    measured.freq_min_ghz = measured.freq_max_ghz;
  return measured;
}

}  // namespace crvios::resources
