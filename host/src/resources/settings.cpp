// Strict parser of a profile's "resources" object: every key is known, every
// value has the right type and range, and every error names the file, the
// JSON path, what was expected and what was found.
#include "crvios/host/resources/settings.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "crvios/host/error.hpp"

namespace crvios::resources {

double TimeTable::at(double t_s) const {
  if (points.empty()) return 0.0;
  // Last point whose time is <= t_s; before the first point, its value.
  auto it = std::upper_bound(points.begin(), points.end(), t_s,
                             [](double t, const std::pair<double, double>& p) { return t < p.first; });
  if (it == points.begin()) return points.front().second;
  return std::prev(it)->second;
}

bool StressSettings::active_at(double t_s) const {
  if (!enabled || !(duration_s > 0) || t_s < start_s) return false;
  const double since = t_s - start_s;
  if (period_s <= 0) return since < duration_s;  // a single window
  return std::fmod(since, period_s) < duration_s;
}

namespace {

using nlohmann::json;

std::string describe(const json& v) {
  std::string text = v.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  const char* type = v.is_object()    ? "object"
                     : v.is_array()   ? "array"
                     : v.is_string()  ? "string"
                     : v.is_boolean() ? "boolean"
                     : v.is_number()  ? "number"
                                      : "null";
  return std::string(type) + " " + text;
}

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& path, const std::string& expected, const json& found) const {
    throw InputError(file_ + ": " + path + ": expected " + expected + ", found " + describe(found));
  }

  void only_keys(const json& obj, const std::string& path, const std::set<std::string>& allowed) const {
    if (!obj.is_object()) fail(path, "an object", obj);
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      if (allowed.count(it.key()) == 0) {
        std::string list;
        for (const auto& k : allowed) list += (list.empty() ? "" : ", ") + k;
        throw InputError(file_ + ": " + path + "/" + it.key() + ": unknown key (expected one of: " + list + ")");
      }
    }
  }

  double number(const json& v, const std::string& path, double lo, double hi, bool lo_open,
                const std::string& range_text) const {
    if (!v.is_number()) fail(path, "a number " + range_text, v);
    const double x = v.get<double>();
    if (!std::isfinite(x) || x > hi || (lo_open ? !(x > lo) : x < lo)) fail(path, "a number " + range_text, v);
    return x;
  }

  long integer(const json& v, const std::string& path, long lo, long hi) const {
    const std::string range = "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v.is_number_integer()) fail(path, "an integer " + range, v);
    const long x = v.get<long>();
    if (x < lo || x > hi) fail(path, "an integer " + range, v);
    return x;
  }

  std::string choice(const json& v, const std::string& path, const std::set<std::string>& options) const {
    std::string list;
    for (const auto& o : options) list += (list.empty() ? "" : " | ") + ("\"" + o + "\"");
    if (!v.is_string() || options.count(v.get<std::string>()) == 0) fail(path, "one of " + list, v);
    return v.get<std::string>();
  }

  /// [[t_s, value], ...] with t_s >= 0 strictly increasing and value in [lo, hi].
  TimeTable table(const json& v, const std::string& path, double lo, double hi, const std::string& range_text) const {
    const std::string shape = "a non-empty array of [t_s, value] pairs";
    if (!v.is_array() || v.empty()) fail(path, shape, v);
    TimeTable t;
    for (size_t i = 0; i < v.size(); ++i) {
      const std::string p = path + "/" + std::to_string(i);
      const json& row = v[i];
      if (!row.is_array() || row.size() != 2) fail(p, "a [t_s, value] pair", row);
      const double ts = number(row[0], p + "/0", 0.0, 1e9, false, ">= 0 (seconds from the sequence start)");
      const double val = number(row[1], p + "/1", lo, hi, false, range_text);
      if (!t.points.empty() && !(ts > t.points.back().first))
        fail(p + "/0", "a time greater than the previous row's " + std::to_string(t.points.back().first), row[0]);
      t.points.emplace_back(ts, val);
    }
    return t;
  }

 private:
  std::string file_;
};

}  // namespace

ResourceSettings parse_resource_settings(const nlohmann::json& j, const std::string& file,
                                         const std::string& json_path) {
  const Reader r(file);
  const std::string& base = json_path;
  r.only_keys(j, base, {"mode", "sample_period_s", "core", "cpu", "scripted", "virtual", "stress"});
  ResourceSettings s;

  if (j.contains("mode")) {
    const std::string m = r.choice(j["mode"], base + "/mode", {"proc", "scripted", "virtual"});
    s.mode = m == "proc" ? Mode::Proc : m == "scripted" ? Mode::Scripted : Mode::Virtual;
  }
  if (j.contains("sample_period_s"))
    s.sample_period_s = r.number(j["sample_period_s"], base + "/sample_period_s", 0.0, 3600.0, true, "in (0, 3600]");
  if (j.contains("core")) s.core = static_cast<int>(r.integer(j["core"], base + "/core", -1, 1023));

  if (j.contains("cpu")) {
    const std::string p = base + "/cpu";
    const json& c = j["cpu"];
    r.only_keys(c, p, {"cores", "freq_max_ghz", "freq_min_ghz"});
    if (c.contains("cores")) s.cpu.cores = static_cast<uint32_t>(r.integer(c["cores"], p + "/cores", 1, 1024));
    if (c.contains("freq_max_ghz"))
      s.cpu.freq_max_ghz = r.number(c["freq_max_ghz"], p + "/freq_max_ghz", 0.0, 10.0, true, "in (0, 10] GHz");
    if (c.contains("freq_min_ghz"))
      s.cpu.freq_min_ghz = r.number(c["freq_min_ghz"], p + "/freq_min_ghz", 0.0, 10.0, true, "in (0, 10] GHz");
    if (s.cpu.freq_max_ghz && s.cpu.freq_min_ghz && *s.cpu.freq_min_ghz > *s.cpu.freq_max_ghz)
      r.fail(p + "/freq_min_ghz", "a value <= freq_max_ghz (" + std::to_string(*s.cpu.freq_max_ghz) + ")",
             c["freq_min_ghz"]);
  }

  if (j.contains("scripted")) {
    if (s.mode != Mode::Scripted)
      throw InputError(file + ": " + base + "/scripted: only used with \"mode\": \"scripted\" (mode is not scripted)");
    s.scripted = r.table(j["scripted"], base + "/scripted", 0.0, 100.0, "in [0, 100] (percent)");
  } else if (s.mode == Mode::Scripted) {
    throw InputError(file + ": " + base + "/scripted: required with \"mode\": \"scripted\" (a [[t_s, chi_percent], ...] table)");
  }

  if (j.contains("virtual")) {
    const std::string p = base + "/virtual";
    if (s.mode != Mode::Virtual)
      throw InputError(file + ": " + p + ": only used with \"mode\": \"virtual\" (mode is not virtual)");
    const json& v = j["virtual"];
    r.only_keys(v, p, {"reference_freq_ghz", "relative_ipc", "external_load"});
    if (v.contains("reference_freq_ghz"))
      s.reference_freq_ghz =
          r.number(v["reference_freq_ghz"], p + "/reference_freq_ghz", 0.0, 10.0, true, "in (0, 10] GHz");
    if (v.contains("relative_ipc"))
      s.relative_ipc = r.number(v["relative_ipc"], p + "/relative_ipc", 0.0, 10.0, true,
                                "in (0, 10] (the emulated core's work per clock cycle relative to this machine's)");
    if (v.contains("external_load")) s.external_load = r.table(v["external_load"], p + "/external_load", 0.0, 100.0, "in [0, 100] (percent)");
  }

  if (j.contains("stress")) {
    const std::string p = base + "/stress";
    const json& st = j["stress"];
    r.only_keys(st, p, {"start_s", "period_s", "duration_s", "load_percent", "method"});
    s.stress.enabled = true;
    if (st.contains("start_s")) s.stress.start_s = r.number(st["start_s"], p + "/start_s", 0.0, 1e9, false, ">= 0");
    if (!st.contains("duration_s"))
      throw InputError(file + ": " + p + "/duration_s: required (seconds of each stress window, > 0)");
    s.stress.duration_s = r.number(st["duration_s"], p + "/duration_s", 0.0, 1e9, true, "> 0");
    if (st.contains("period_s")) {
      s.stress.period_s = r.number(st["period_s"], p + "/period_s", 0.0, 1e9, true, "> 0 (omit for one window)");
      if (s.stress.period_s < s.stress.duration_s)
        r.fail(p + "/period_s", "a period >= duration_s (" + std::to_string(s.stress.duration_s) + ")",
               st["period_s"]);
    }
    if (st.contains("load_percent"))
      s.stress.load_percent = r.number(st["load_percent"], p + "/load_percent", 0.0, 100.0, true, "in (0, 100]");
    if (st.contains("method")) {
      s.stress.method = r.choice(st["method"], p + "/method", {"threads", "stress-ng", "emulated"});
      if (s.stress.method == "emulated" && s.mode != Mode::Virtual)
        throw InputError(file + ": " + p + "/method: \"emulated\" loads only an emulated board and needs "
                         "\"mode\": \"virtual\"; use \"threads\" or \"stress-ng\" to load this machine");
    }
  }
  return s;
}

}  // namespace crvios::resources
