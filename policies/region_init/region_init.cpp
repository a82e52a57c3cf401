#include "region_init.hpp"

#include "table_files.hpp"

#include <crvios/core/json/nesting.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

namespace crvios::policies {

using nlohmann::json;

Region classify_region(uint32_t cores, double freq_max_ghz, double r1_max_ghz, double r2_max_ghz) {
  if (cores <= 1 || freq_max_ghz < r1_max_ghz) return Region::R1;
  if (freq_max_ghz <= r2_max_ghz) return Region::R2;
  return Region::R3;
}

namespace {

[[noreturn]] void bad(const std::string& path, const std::string& what) {
  throw sdk::ConfigError("region_init config " + path + ": " + what);
}

std::string found(const json& v) {
  std::string t = v.dump();
  return t.size() > 50 ? t.substr(0, 47) + "..." : t;
}

std::vector<double> parse_poly(const json& v, const std::string& path) {
  if (!v.is_array() || v.empty() || v.size() > 4)
    bad(path, "expected 1 to 4 polynomial coefficients [c0, c1, ...], found " + found(v));
  std::vector<double> c;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
      bad(path + "/" + std::to_string(i), "expected a number, found " + found(v[i]));
    c.push_back(v[i].get<double>());
  }
  return c;
}

double evaluate(const std::vector<double>& c, double nu) {
  double value = 0, power = 1;
  for (double k : c) {
    value += k * power;
    power *= nu;
  }
  return value;
}

const char* region_name(Region r) { return r == Region::R1 ? "R1" : r == Region::R2 ? "R2" : "R3"; }

}  // namespace

CoefficientTable parse_coefficient_table(const std::string& json_text, const std::string& path) {
  if (const auto deep = core::find_json_too_deep(json_text)) bad(path + deep->pointer, deep->message());
  json t;
  try {
    t = json::parse(json_text);
  } catch (const json::exception& e) {
    bad(path, std::string("not JSON: ") + e.what());
  }
  if (!t.is_object()) bad(path, "expected an object {\"nu_unit\", \"regions\"}, found " + found(t));
  CoefficientTable table;
  // Keys starting with '_' are data kept with the table (its _comment, a
  // fitted table's _fit: the sweep and the fit it came from).
  for (auto it = t.begin(); it != t.end(); ++it)
    if (it.key() != "nu_unit" && it.key() != "regions" && it.key().rfind('_', 0) != 0)
      bad(path + "/" + it.key(), "unknown key (expected nu_unit, regions, or _<anything> for notes)");
  if (t.contains("nu_unit")) {
    const json& u = t["nu_unit"];
    if (u == "MHz") table.nu_scale = 1000.0;
    else if (u == "GHz") table.nu_scale = 1.0;
    else bad(path + "/nu_unit", "expected \"MHz\" or \"GHz\", found " + found(u));
  }
  if (!t.contains("regions") || !t["regions"].is_object())
    bad(path + "/regions", "required: an object with R1, R2 and R3");
  const json& regions = t["regions"];
  for (auto it = regions.begin(); it != regions.end(); ++it)
    if (it.key() != "R1" && it.key() != "R2" && it.key() != "R3")
      bad(path + "/regions/" + it.key(), "unknown region (expected R1, R2, R3)");
  for (Region r : {Region::R1, Region::R2, Region::R3}) {
    const std::string rp = path + "/regions/" + region_name(r);
    if (!regions.contains(region_name(r))) bad(rp, "required (every CPU falls in one of R1, R2, R3)");
    const json& outputs = regions[region_name(r)];
    if (!outputs.is_object()) bad(rp, "expected an object {<parameter id>: <polynomial>}, found " + found(outputs));
    std::vector<TableOutput>& list = table.regions[r];
    bool has_rows = false, has_cols = false, needs_grid = false;
    for (auto o = outputs.begin(); o != outputs.end(); ++o) {
      const std::string op = rp + "/" + o.key();
      if (o.key().empty() || o.key().size() >= CRVIOS_ID_SIZE) bad(op, "a parameter id of 1 to 63 characters");
      TableOutput out;
      out.param = o.key();
      if (o.value().is_object()) {
        for (auto k = o.value().begin(); k != o.value().end(); ++k)
          if (k.key() != "poly" && k.key() != "per_cell") bad(op + "/" + k.key(), "unknown key (expected poly, per_cell)");
        if (!o.value().contains("poly")) bad(op + "/poly", "required");
        out.poly = parse_poly(o.value()["poly"], op + "/poly");
        if (o.value().contains("per_cell")) {
          if (!o.value()["per_cell"].is_boolean())
            bad(op + "/per_cell", "expected true or false, found " + found(o.value()["per_cell"]));
          out.per_cell = o.value()["per_cell"].get<bool>();
        }
      } else {
        out.poly = parse_poly(o.value(), op);
      }
      has_rows |= out.param == CRVIOS_PARAM_FRONTEND_GRID_ROWS;
      has_cols |= out.param == CRVIOS_PARAM_FRONTEND_GRID_COLS;
      needs_grid |= out.per_cell;
      list.push_back(std::move(out));
    }
    if (needs_grid && !(has_rows && has_cols))
      bad(rp, "a per_cell output needs " CRVIOS_PARAM_FRONTEND_GRID_ROWS " and " CRVIOS_PARAM_FRONTEND_GRID_COLS
              " in the same region");
  }
  return table;
}

std::vector<InitialValue> compute_initial(const CoefficientTable& table, Region region, double nu_ghz,
                                          double r1_max_ghz, double r2_max_ghz, const EstimatorParams& params) {
  double nu = nu_ghz;
  if (region == Region::R1) nu = std::min(nu, r1_max_ghz);
  if (region == Region::R2) nu = std::clamp(nu, r1_max_ghz, r2_max_ghz);
  if (region == Region::R3) nu = std::max(nu, r2_max_ghz);
  nu *= table.nu_scale;

  const auto& outputs = table.regions.at(region);
  std::vector<InitialValue> values;
  auto apply = [&](const TableOutput& o, double raw) {
    InitialValue v;
    v.param = o.param;
    v.raw = raw;
    const long i = params.find(o.param);
    v.declared = i >= 0;
    v.value = v.declared ? params.fit(static_cast<size_t>(i), raw) : std::round(raw);
    values.push_back(v);
    return v.value;
  };
  // Plain outputs first: per-cell counts multiply the grid as applied.
  double rows = 0, cols = 0;
  for (const TableOutput& o : outputs) {
    if (o.per_cell) continue;
    const double applied = apply(o, evaluate(o.poly, nu));
    if (o.param == CRVIOS_PARAM_FRONTEND_GRID_ROWS) rows = applied;
    if (o.param == CRVIOS_PARAM_FRONTEND_GRID_COLS) cols = applied;
  }
  for (const TableOutput& o : outputs)
    if (o.per_cell) apply(o, evaluate(o.poly, nu) * rows * cols);
  return values;
}

namespace {

CoefficientTable load_table_file(const std::string& file, const std::string& config_path) {
  const std::string text = read_table_file(file, config_path);
  try {
    return parse_coefficient_table(text, "");
  } catch (const sdk::ConfigError& e) {
    // Say which file is malformed, then where in it (the JSON path).
    std::string inner = e.what();
    for (const std::string prefix : {"region_init config ", ": "})
      if (inner.rfind(prefix, 0) == 0) inner = inner.substr(prefix.size());
    throw sdk::ConfigError("region_init table file " + file + " (config " + config_path + "): " + inner);
  }
}

std::string string_key(const json& c, const char* key) {
  if (!c[key].is_string() || c[key].get<std::string>().empty())
    bad(std::string("/") + key, "expected a non-empty string, found " + found(c[key]));
  return c[key].get<std::string>();
}

std::string absolute(const std::string& path) { return std::filesystem::absolute(path).lexically_normal().string(); }

}  // namespace

RegionInit::RegionInit(const crvios_policy_config& config) : sdk::Policy(config) {
  r1_max_ = declare_param({"r1_max_ghz", "R1/R2 boundary: R1 below this nu_max", "GHz", 0.1, 10.0, 1.2, false, false});
  r2_max_ = declare_param({"r2_max_ghz", "R2/R3 boundary: R3 above this nu_max", "GHz", 0.1, 10.0, 2.1, false, false});
  json c;
  if (const auto deep = core::find_json_too_deep(config.config_json ? config.config_json : ""))
    bad(deep->pointer, deep->message());
  try {
    c = json::parse(config.config_json ? config.config_json : "{}");
  } catch (const json::exception& e) {
    bad("", std::string("not JSON: ") + e.what());
  }
  if (!c.is_object()) bad("", "expected an object, found " + found(c));
  for (auto it = c.begin(); it != c.end(); ++it)
    if (it.key() != "table" && it.key() != "tables" && it.key() != "table_file" && it.key() != "table_dir")
      bad("/" + it.key(), "unknown key (expected table, tables, table_file, table_dir)");
  // No tables at all (e.g. "{}") is a policy that only reports the region;
  // tables that are present must be valid.
  if (c.contains("tables")) {
    if (!c["tables"].is_object() || c["tables"].empty())
      bad("/tables", "expected an object {<estimator id>: <coefficient table>} with at least one table, found " +
                         found(c["tables"]));
    for (auto it = c["tables"].begin(); it != c["tables"].end(); ++it)
      tables_[it.key()] = parse_coefficient_table(it.value().dump(), "/tables/" + it.key());
  }
  if (c.contains("table_file")) {
    if (c.contains("table")) bad("/table_file", "give either table (a name) or table_file (a path), not both");
    // Relative to the working directory, like a path on the command line.
    const std::string file = absolute(string_key(c, "table_file"));
    table_name_ = file;
    tables_[table_name_] = load_table_file(file, "/table_file");
  }
  if (c.contains("table_dir") && !c.contains("table"))
    bad("/table_dir", "names where the table given by table is looked for; table is missing");
  if (!c.contains("table")) return;
  table_name_ = string_key(c, "table");
  if (tables_.count(table_name_) > 0) return;  // an inline table of that name
  const bool plain = std::all_of(table_name_.begin(), table_name_.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.';
  });
  if (!plain || table_name_[0] == '.')
    bad("/table", "a table name is letters, digits, '_', '-', '.' (for a path use table_file), found " +
                      found(c["table"]));
  const std::vector<std::string> dirs =
      c.contains("table_dir") ? std::vector<std::string>{absolute(string_key(c, "table_dir"))} : default_table_dirs();
  std::string searched;
  for (const std::string& dir : dirs) {
    const std::string file = dir + "/" + table_name_ + ".json";
    if (std::filesystem::is_regular_file(file)) {
      tables_[table_name_] = load_table_file(file, "/table");
      return;
    }
    searched += (searched.empty() ? "" : ", ") + file;
  }
  bad("/table", "no table named \"" + table_name_ + "\"" + (c.contains("tables") ? " in /tables" : "") +
                    " and no table file " + (searched.empty() ? "(the plugin's folder is unknown)" : searched));
}

int32_t RegionInit::on_start(const crvios_policy_context& context, crvios_decision& initial) {
  const double r1 = param(r1_max_), r2 = param(r2_max_);
  if (r1 > r2) return fail("region_init: r1_max_ghz must not exceed r2_max_ghz", CRVIOS_ERR_BAD_CONFIG);
  const std::string estimator = context.estimator_id ? context.estimator_id : "";
  const std::string name = table_name_.empty() ? estimator : table_name_;
  if (!(context.cpu.freq_max_ghz > 0) || context.cpu.cores == 0)
    return fail("region_init: the CPU spec has no clock or no cores", CRVIOS_ERR_INVALID_ARGUMENT);
  region_ = classify_region(context.cpu.cores, context.cpu.freq_max_ghz, r1, r2);
  sdk::add_diagnostic(initial, "region", static_cast<double>(region_));
  sdk::add_diagnostic(initial, "cores", context.cpu.cores);
  sdk::add_diagnostic(initial, "nu_max_ghz", context.cpu.freq_max_ghz);
  const std::string where = std::string(region_name(region_)) + " (" + std::to_string(context.cpu.cores) +
                            " cores, nu_max " + fmt(context.cpu.freq_max_ghz) + " GHz)";
  if (tables_.empty()) {
    sdk::set_reason(initial, where + ": no coefficient tables in the config, no parameter set");
    return CRVIOS_OK;
  }
  const auto table = tables_.find(name);
  if (table == tables_.end()) {
    std::string have;
    for (const auto& t : tables_) have += (have.empty() ? "" : ", ") + t.first;
    return fail("region_init: no coefficient table for estimator \"" + estimator + "\" (config.tables has: " + have +
                    "; or name one with config.table)",
                CRVIOS_ERR_BAD_CONFIG);
  }
  const EstimatorParams params(context);
  const auto values = compute_initial(table->second, region_, context.cpu.freq_max_ghz, r1, r2, params);

  int32_t status = CRVIOS_OK;
  std::string reason = where + ", table " + name + ":";
  std::string skipped;
  for (const InitialValue& v : values) {
    if (!v.declared) {
      skipped += " " + v.param;
      continue;
    }
    if (sdk::add_change(initial, v.param, v.value) != CRVIOS_OK) status = CRVIOS_ERR_BUFFER_TOO_SMALL;
    sdk::add_diagnostic(initial, "table." + v.param, v.raw);
    reason += " " + v.param + "=" + fmt(v.value);
  }
  if (!skipped.empty()) reason += "; not declared by the estimator:" + skipped;
  sdk::set_reason(initial, reason);
  return status;
}

int32_t RegionInit::on_decide(const crvios_frame_context& /*frame*/, crvios_decision& out) {
  // All of region_init's work is done at start; it never drops a frame.
  out.drop = 0;
  return CRVIOS_OK;
}

}  // namespace crvios::policies
