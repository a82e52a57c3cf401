#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "harness.hpp"
#include "region_init.hpp"

using crvios::policies::classify_region;
using crvios::policies::Region;
using crvios::policies::RegionInit;

namespace {

const std::string kTables = CRVIOS_POLICY_SOURCE_DIR "/region_init/tables";

/// Config naming a table of the source tree's tables folder (the unit test
/// links the logic, not the plugin library that finds its folder itself).
std::string named(const std::string& table) {
  nlohmann::json c;
  c["table"] = table;
  c["table_dir"] = kTables;
  return c.dump();
}

/// The paper's tables as printed: S-MSCKF (msckf-paper.json) for the
/// harness's default estimator, else the one named like the estimator.
std::string paper_config(const std::string& estimator = "msckf") {
  return named(estimator == "msckf" ? "msckf-paper" : estimator);
}

nlohmann::json table_json(const std::string& name) {
  std::ifstream f(kTables + "/" + name + ".json");
  REQUIRE(f.good());
  return nlohmann::json::parse(f);
}

/// The fitted tables of tables/ (those with a _fit key), by name.
std::vector<std::pair<std::string, nlohmann::json>> fitted_tables() {
  std::vector<std::pair<std::string, nlohmann::json>> fitted;
  for (const auto& entry : std::filesystem::directory_iterator(kTables)) {
    if (entry.path().extension() != ".json") continue;
    const std::string name = entry.path().stem().string();
    nlohmann::json table = table_json(name);
    if (table.contains("_fit")) fitted.emplace_back(name, std::move(table));
  }
  return fitted;
}

struct Started {
  test::Decision initial;
  int32_t status = 0;
  Region region = Region::R1;
};

Started start(const test::Estimator& e, const std::string& config_text) {
  RegionInit p(test::config(config_text.c_str()));
  Started s;
  const crvios_policy_context ctx = e.context();
  s.status = p.on_start(ctx, s.initial.d);
  s.region = p.region();
  return s;
}

double change(const Started& s, const char* id) {
  double v = -1;
  REQUIRE_MESSAGE(s.initial.has_change(id, &v), id);
  return v;
}

test::Estimator board(uint32_t cores, double ghz) {
  test::Estimator e;
  e.cpu.cores = cores;
  e.cpu.freq_max_ghz = ghz;
  return e;
}

}  // namespace

TEST_CASE("region classification: the paper's boards and the boundaries") {
  CHECK(classify_region(4, 1.5) == Region::R2);  // Raspberry Pi 4B
  CHECK(classify_region(2, 1.7) == Region::R2);  // Intel i3-4010U
  CHECK(classify_region(8, 3.5) == Region::R3);  // desktop
  CHECK(classify_region(1, 1.0) == Region::R1);
  CHECK(classify_region(1, 2.5) == Region::R1);  // single core: R1 whatever its clock
  CHECK(classify_region(4, 1.0) == Region::R1);  // slow multi-core: R1
  CHECK(classify_region(2, 1.2) == Region::R2);
  CHECK(classify_region(2, 2.1) == Region::R2);
  CHECK(classify_region(2, 2.1001) == Region::R3);
  CHECK(classify_region(2, 1.1999) == Region::R1);
}

TEST_CASE("region_init: S-MSCKF table on the i3-4010U (2 x 1.7 GHz, R2)") {
  const Started s = start(board(2, 1.7), paper_config());
  REQUIRE(s.status == CRVIOS_OK);
  CHECK(s.region == Region::R2);
  CHECK(change(s, "frontend.grid_rows") == 4);        // 1.2 + 0.0015*1700 = 3.75
  CHECK(change(s, "frontend.grid_cols") == 5);        // 2.2 + 0.0015*1700 = 4.75
  CHECK(change(s, "frontend.max_features") == 92);    // (0.0033*1700 - 1) = 4.61 per cell x 20 cells
  CHECK(change(s, "backend.max_iterations") == 3);    // 0.0045*1700 - 4.3 = 3.35
  CHECK(s.initial.d.change_count == 4);
  CHECK(s.initial.diag("region") == 2);
  CHECK(s.initial.diag("table.frontend.max_features") == doctest::Approx(92.2));
  CHECK(s.initial.reason().find("R2 (2 cores, nu_max 1.7 GHz), table msckf-paper:") == 0);
}

TEST_CASE("region_init: S-MSCKF table on the Raspberry Pi 4B (4 x 1.5 GHz, R2)") {
  const Started s = start(board(4, 1.5), paper_config());
  REQUIRE(s.status == CRVIOS_OK);
  CHECK(s.region == Region::R2);
  CHECK(change(s, "frontend.grid_rows") == 3);      // 3.45
  CHECK(change(s, "frontend.grid_cols") == 4);      // 4.45
  CHECK(change(s, "frontend.max_features") == 47);  // 3.95 x 12 = 47.4
  CHECK(change(s, "backend.max_iterations") == 2);  // 2.45
}

TEST_CASE("region_init: S-MSCKF table on a 3.5 GHz desktop (R3) and a 1 GHz single core (R1)") {
  const Started r3 = start(board(8, 3.5), paper_config());
  CHECK(r3.region == Region::R3);
  CHECK(change(r3, "frontend.grid_rows") == 5);
  CHECK(change(r3, "frontend.grid_cols") == 6);
  CHECK(change(r3, "frontend.max_features") == 150);  // 5 per cell x 30
  CHECK(change(r3, "backend.max_iterations") == 30);  // 0.018*3500 - 22 = 41, clamped to the declared max 30
  CHECK(r3.initial.diag("table.backend.max_iterations") == doctest::Approx(41.0));

  const Started r1 = start(board(1, 1.0), paper_config());
  CHECK(r1.region == Region::R1);
  CHECK(change(r1, "frontend.grid_rows") == 3);
  CHECK(change(r1, "frontend.grid_cols") == 4);
  CHECK(change(r1, "frontend.max_features") == 46);  // (0.004*1000 - 0.2) = 3.8 x 12 = 45.6
  CHECK(change(r1, "backend.max_iterations") == 1);

  // A single core at 2.5 GHz is R1; its polynomial is evaluated at 1.2 GHz.
  const Started fast1 = start(board(1, 2.5), paper_config());
  CHECK(fast1.region == Region::R1);
  CHECK(change(fast1, "frontend.max_features") == 55);  // (0.004*1200 - 0.2) = 4.6 x 12 = 55.2
}

TEST_CASE("region_init: VINS-Mono and OKVIS tables, only declared parameters") {
  test::Estimator vins = board(2, 1.7);
  vins.id = "vins";
  vins.params = {test::param("frontend.max_features", 20, 400, 150, true, true),
                 test::param("backend.window_size", 4, 20, 10, true, false),
                 test::param("backend.max_iterations", 1, 20, 8, true, false)};
  vins.reset_values();
  const Started v = start(vins, paper_config("vins"));
  CHECK(change(v, "backend.window_size") == 8);      // 16.4 - 0.0153*1700 + 5.952e-6*1700^2 = 7.59
  CHECK(change(v, "frontend.max_features") == 90);   // 0.1*1700 - 80
  CHECK(change(v, "backend.max_iterations") == 4);
  CHECK(v.initial.d.change_count == 3);

  test::Estimator okvis = board(2, 1.7);
  okvis.id = "okvis";
  okvis.params = {test::param("frontend.max_features", 20, 800, 400, true, false),
                  test::param("backend.keyframe_window", 2, 10, 5, true, false),
                  test::param("backend.max_iterations", 1, 20, 10, true, false)};
  okvis.reset_values();
  const Started o = start(okvis, paper_config("okvis"));
  CHECK(change(o, "backend.keyframe_window") == 5);
  CHECK(change(o, "frontend.max_features") == 109);  // 0.078*1700 - 23.33 = 109.27
  CHECK(change(o, "backend.max_iterations") == 4);   // 4.35
  CHECK_FALSE(o.initial.has_change("backend.imu_window"));  // not declared by this estimator
  CHECK(o.initial.reason().find("not declared by the estimator: backend.imu_window") != std::string::npos);

  // config.table chooses the table whatever the estimator's id.
  test::Estimator other = board(8, 3.5);
  other.id = "my_filter";
  const Started chosen = start(other, named("msckf-paper"));
  CHECK(chosen.status == CRVIOS_OK);
  CHECK(change(chosen, "frontend.max_features") == 150);
}

TEST_CASE("region_init: configuration errors") {
  test::Estimator unknown = board(2, 1.7);
  unknown.id = "rovio";
  nlohmann::json inline_tables;
  inline_tables["tables"]["msckf"] = table_json("msckf-paper");
  CHECK(start(unknown, inline_tables.dump()).status == CRVIOS_ERR_BAD_CONFIG);

  auto error_of = [](const char* json) -> std::string {
    try {
      RegionInit p(test::config(json));
    } catch (const crvios::sdk::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  CHECK(error_of("{}").empty());  // no tables: reports the region only
  CHECK(error_of(R"({"tables": {}})").find("/tables: expected an object") != std::string::npos);
  CHECK(error_of(R"({"tables": {"x": {"regions": {"R1": {}, "R2": {}}}}})") ==
        "region_init config /tables/x/regions/R3: required (every CPU falls in one of R1, R2, R3)");
  CHECK(error_of(R"({"tables": {"x": {"regions": {"R1": {"a": [1, "b"]}, "R2": {}, "R3": {}}}}})") ==
        "region_init config /tables/x/regions/R1/a/1: expected a number, found \"b\"");
  CHECK(error_of(R"({"tables": {"x": {"regions": {"R1": {"a": {"poly": [1], "per_cell": true}}, "R2": {}, "R3": {}}}}})")
            .find("per_cell output needs frontend.grid_rows") != std::string::npos);
  CHECK(error_of(R"({"tables": {"x": {"nu_unit": "kHz", "regions": {}}}})") ==
        "region_init config /tables/x/nu_unit: expected \"MHz\" or \"GHz\", found \"kHz\"");
  // '_' keys are notes kept with a table (a fitted table's _fit); others are refused.
  CHECK(error_of(R"({"tables": {"x": {"_fit": {"epsilon": 0.1}, "regions": {"R1": {}, "R2": {}, "R3": {}}}}})").empty());
  CHECK(error_of(R"({"tables": {"x": {"fit": {}, "regions": {"R1": {}, "R2": {}, "R3": {}}}}})") ==
        "region_init config /tables/x/fit: unknown key (expected nu_unit, regions, or _<anything> for notes)");
  CHECK(error_of(R"({"tabels": {}})") ==
        "region_init config /tabels: unknown key (expected table, tables, table_file, table_dir)");
  const std::string dir_json = nlohmann::json(kTables).dump();
  CHECK(error_of((R"({"table": "y", "table_dir": )" + dir_json + R"(, "tables": {"x": {"regions": {"R1": {}, "R2": {}, "R3": {}}}}})").c_str()) ==
        "region_init config /table: no table named \"y\" in /tables and no table file " + kTables + "/y.json");
  CHECK(error_of(R"({"table": "../profiles/msckf"})").find("region_init config /table: a table name is letters") == 0);
  CHECK(error_of(R"({"table_dir": "/tmp"})") ==
        "region_init config /table_dir: names where the table given by table is looked for; table is missing");
  CHECK(error_of(R"({"table": "msckf", "table_file": "/x.json"})") ==
        "region_init config /table_file: give either table (a name) or table_file (a path), not both");
  const std::string deep = R"({"tables": {"x": )" + std::string(100000, '[');
  CHECK(error_of(deep.c_str()) ==
        "region_init config /tables/x/0/0/0/0/0/0/…: JSON nested deeper than 64 levels (line 1, column 80)");
}

TEST_CASE("region_init: tables by name, by file, inline; the file's errors name its path") {
  // msckf.json: the paper's S-MSCKF table with Phi x 150/80, as the CRVIOS
  // profiles use it: 4.61 x 1.875 = 8.64 per cell x 20 on the i3.
  const Started by_name = start(board(2, 1.7), named("msckf"));
  REQUIRE(by_name.status == CRVIOS_OK);
  CHECK(change(by_name, "frontend.max_features") == 173);
  CHECK(change(by_name, "frontend.grid_rows") == 4);
  CHECK(change(by_name, "backend.max_iterations") == 3);

  // An inline table of the requested name wins over the file.
  nlohmann::json c;
  c["table"] = "msckf";
  c["table_dir"] = kTables;
  c["tables"]["msckf"] = table_json("msckf-paper");  // with its _comment
  CHECK(change(start(board(2, 1.7), c.dump()), "frontend.max_features") == 92);

  // A file by path, absolute or relative to the working directory.
  const std::string file = kTables + "/vins.json";
  test::Estimator vins = board(2, 1.7);
  vins.id = "my_vins";
  vins.params = {test::param("frontend.max_features", 20, 400, 150, true, true)};
  vins.reset_values();
  nlohmann::json by_file;
  by_file["table_file"] = file;
  CHECK(change(start(vins, by_file.dump()), "frontend.max_features") == 90);
  by_file["table_file"] = std::filesystem::relative(file).string();
  CHECK(change(start(vins, by_file.dump()), "frontend.max_features") == 90);

  auto error_of = [](const nlohmann::json& config) -> std::string {
    try {
      RegionInit p(test::config(config.dump().c_str()));
    } catch (const crvios::sdk::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  const std::filesystem::path tmp = std::filesystem::path(CRVIOS_TEST_TMP_DIR) / "region_init";
  std::filesystem::create_directories(tmp);
  const std::string missing = (tmp / "absent.json").string();
  CHECK(error_of({{"table_file", missing}}).find("region_init config /table_file: cannot read table file " + missing) ==
        0);
  const std::string broken = (tmp / "broken.json").string();
  std::ofstream(broken) << R"({"nu_unit": "MHz", "regions": {"R1": {}, "R2": {}}})";
  CHECK(error_of({{"table_file", broken}}) == "region_init table file " + broken +
                                                  " (config /table_file): /regions/R3: required (every CPU falls in one "
                                                  "of R1, R2, R3)");
  const std::string not_json = (tmp / "broken.json").string();
  std::ofstream(not_json) << "{\"regions\": ";
  CHECK(error_of({{"table", "broken"}, {"table_dir", tmp.string()}})
            .find("region_init table file " + not_json + " (config /table): not JSON") == 0);
  // A table file is refused at the point where it nests deeper than 64 levels, before it is parsed.
  const std::string deep = (tmp / "deep.json").string();
  const std::string prefix = "{\"nu_unit\": \"GHz\",\n  \"regions\": {\"R1\": {\"a\": ";
  std::ofstream(deep) << prefix << std::string(1000000, '[') << std::string(1000000, ']') << "}}}";
  CHECK(error_of({{"table_file", deep}}) ==
        "region_init table file " + deep + " (config /table_file): /regions/R1/a/0/0/0/0/0/…: JSON nested deeper than " +
            "64 levels (line 2, column " + std::to_string(prefix.size() - prefix.find('\n') - 1 + 62) + ")");
}

TEST_CASE("region_init: without tables it reports the region and sets nothing") {
  const Started s = start(board(4, 1.5), "{}");
  CHECK(s.status == CRVIOS_OK);
  CHECK(s.region == Region::R2);
  CHECK(s.initial.d.change_count == 0);
  CHECK(s.initial.diag("region") == 2);
  CHECK(s.initial.reason() == "R2 (4 cores, nu_max 1.5 GHz): no coefficient tables in the config, no parameter set");
}

TEST_CASE("region_init: deterministic and never drops") {
  const Started a = start(board(2, 1.7), paper_config()), b = start(board(2, 1.7), paper_config());
  REQUIRE(a.initial.d.change_count == b.initial.d.change_count);
  for (uint32_t i = 0; i < a.initial.d.change_count; ++i) {
    CHECK(std::string(a.initial.changes[i].id) == b.initial.changes[i].id);
    CHECK(a.initial.changes[i].value == b.initial.changes[i].value);
  }
  RegionInit p(test::config(paper_config().c_str()));
  test::Estimator e;
  test::Decision init, d;
  const crvios_policy_context ctx = e.context();
  REQUIRE(p.on_start(ctx, init.d) == CRVIOS_OK);
  p.on_decide(test::frame_context(e, 0, 0, 0), d.d);
  CHECK(d.d.drop == 0);
  CHECK(d.d.change_count == 0);
}

TEST_CASE("region_init: every table file of tables/ parses (fitted ones with their _fit data)") {
  size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kTables)) {
    if (entry.path().extension() != ".json") continue;
    ++files;
    std::ifstream f(entry.path());
    std::ostringstream text;
    text << f.rdbuf();
    INFO(entry.path().string());
    const crvios::policies::CoefficientTable table = crvios::policies::parse_coefficient_table(text.str(), "");
    CHECK(table.regions.size() == 3);
  }
  CHECK(files >= 4);
}

TEST_CASE("region_init: a fitted table gives, on every board of its fit, the setting the fit chose there") {
  size_t checked = 0;
  for (const auto& fitted : fitted_tables()) {
    const std::string& name = fitted.first;
    const nlohmann::json& table = fitted.second;
    // Iterators, not structured bindings: INFO's lambda cannot capture a
    // binding in C++17 (clang refuses it).
    const nlohmann::json& boards = table["_fit"]["boards"];
    for (auto b = boards.begin(); b != boards.end(); ++b) {
      const std::string board_name = b.key();
      const nlohmann::json& fit = b.value();
      INFO(name << " on " << board_name);
      // Declared with a default no fit chooses, so that every output shows
      // up as a change; the ids live in `ids` while the infos point at them.
      std::vector<std::string> ids;
      for (auto c = fit["chosen"].begin(); c != fit["chosen"].end(); ++c) ids.push_back(c.key());
      test::Estimator e = board(fit["cores"].get<uint32_t>(), fit["freq_max_ghz"].get<double>());
      e.params.clear();
      for (const std::string& id : ids) e.params.push_back(test::param(id.c_str(), 1, 1000, 999, true, false));
      e.reset_values();
      const Started s = start(e, named(name));
      REQUIRE(s.status == CRVIOS_OK);
      CHECK(static_cast<int>(s.region) == std::stoi(fit["region"].get<std::string>().substr(1)));
      for (const std::string& id : ids) {
        INFO(id);
        CHECK(change(s, id.c_str()) == doctest::Approx(fit["chosen"][id].get<double>()));
      }
      ++checked;
    }
  }
  // msckf-fitted, msckf-fitted-w, vins-fitted, vins-fitted-full, okvis-fitted, okvis-fitted-ext: three boards each
  CHECK(checked >= 18);
}

TEST_CASE("region_init: a fitted table names its experiment record, which holds the sweep's results") {
  // _record and _fit.results are paths from the source tree's root.
  const std::filesystem::path root = std::filesystem::path(CRVIOS_POLICY_SOURCE_DIR).parent_path();
  const auto fitted = fitted_tables();
  for (const auto& named_table : fitted) {
    const nlohmann::json& table = named_table.second;
    INFO(named_table.first);
    REQUIRE(table.contains("_record"));
    const std::string record = table["_record"].get<std::string>();
    CHECK(record.rfind("experiments/", 0) == 0);
    CHECK(std::filesystem::is_regular_file(root / record / "README.md"));
    const std::string results = table["_fit"]["results"].get<std::string>();
    CHECK(results.rfind(record + "/", 0) == 0);
    CHECK(std::filesystem::is_regular_file(root / results));
  }
  CHECK(fitted.size() >= 10);
}
