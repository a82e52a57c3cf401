// region_init: the paper's ComputeInitialParameters(CPU_spec). Classifies
// the CPU into R1/R2/R3 and evaluates, per region, polynomials in nu_max
// from a coefficient table: a file of tables/ chosen by name, a file by
// path, or inline in the config (policies/README.md has the rules).
//
// config:
//   {"table": "<name>",                    inline tables.<name>, else <table_dir>/<name>.json
//    "table_dir": "<folder>",              default: the tables installed with the plugin
//    "table_file": "<path>",               instead of table: that file
//    "tables": {"<name>": <table>}}        inline; without table, the estimator's id picks one
//   <table> = {"nu_unit": "MHz" | "GHz",   unit of nu in the polynomials (paper: MHz)
//              "regions": {"R1": {<param id>: <output>, ...}, "R2": {...}, "R3": {...}},
//              "_comment": "..."}          optional
//   <output> = [c0, c1, c2, ...]          value = c0 + c1*nu + c2*nu^2 ...
//            | {"poly": [c0, ...], "per_cell": true}
//              per_cell: the polynomial gives a count per detection-grid cell;
//              the value is multiplied by the region's frontend.grid_rows x
//              frontend.grid_cols (as applied: rounded, clamped).
//
// Regions (the paper's bounds, reading its typo "1.2 <= nu_max >= 2.1" as
// 1.2 <= nu_max <= 2.1):
//   R1: one core, or nu_max < r1_max_ghz (1.2)   (either makes the CPU weak)
//   R2: several cores and r1_max_ghz <= nu_max <= r2_max_ghz (2.1)
//   R3: several cores and nu_max > r2_max_ghz
// A polynomial fitted in a region is evaluated at nu clamped into that
// region's interval (only matters for a single-core CPU faster than 1.2 GHz,
// which is R1 by its core count).
//
// Without any table (config "{}") it only reports the region. With tables,
// one must match (config.table or the estimator's id), else start fails; a
// named or given file that is missing or malformed fails at construction.
// Emits, at start, one change per table output whose parameter the
// estimator declares (other outputs are reported as skipped), fitted to the
// declared bounds and rounded for integer parameters.
#pragma once

#include <crvios/sdk/plugin.hpp>

#include "crvios/policies/estimator_params.hpp"

#include <map>
#include <string>
#include <vector>

namespace crvios::policies {

enum class Region { R1 = 1, R2 = 2, R3 = 3 };

Region classify_region(uint32_t cores, double freq_max_ghz, double r1_max_ghz = 1.2, double r2_max_ghz = 2.1);

struct TableOutput {
  std::string param;
  std::vector<double> poly;  ///< c0, c1, ... in nu
  bool per_cell = false;
};

struct CoefficientTable {
  double nu_scale = 1000.0;  ///< nu = nu_max_ghz * nu_scale (MHz: 1000)
  std::map<Region, std::vector<TableOutput>> regions;
};

/// Parses one table (the value of config.tables.<name>); throws
/// sdk::ConfigError naming the JSON path.
CoefficientTable parse_coefficient_table(const std::string& json_text, const std::string& path);

/// One computed initial value.
struct InitialValue {
  std::string param;
  double raw = 0;       ///< the table's value (per_cell already multiplied)
  double value = 0;     ///< fitted to the declared bounds
  bool declared = false;
};

/// Evaluates the table for `region` at nu_max (GHz), fitting each value to
/// the estimator's declared parameter when it has one.
std::vector<InitialValue> compute_initial(const CoefficientTable& table, Region region, double nu_ghz,
                                          double r1_max_ghz, double r2_max_ghz, const EstimatorParams& params);

class RegionInit : public sdk::Policy {
 public:
  explicit RegionInit(const crvios_policy_config& config);
  int32_t on_start(const crvios_policy_context& context, crvios_decision& initial) override;
  int32_t on_decide(const crvios_frame_context& frame, crvios_decision& out) override;

  Region region() const { return region_; }

 private:
  std::string table_name_;  ///< "" = the estimator's id; a file's absolute path for table_file
  std::map<std::string, CoefficientTable> tables_;
  size_t r1_max_, r2_max_;
  Region region_ = Region::R1;
};

}  // namespace crvios::policies
