// `crvios plot`: the PNGs of a short msckf run, with and without ground
// truth, and the errors for a folder that is no run, for a summary.json
// nested too deep to parse and for a Python that cannot draw. Skipped,
// visibly, where python3 lacks numpy or matplotlib.
#include <crvios/host/error.hpp>
#include <crvios/host/plot/plot.hpp>
#include <crvios/test_support/runs.hpp>
#include <crvios/test_support/sequences.hpp>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// A PNG signature and more than a blank figure's bytes.
void check_png(const fs::path& png) {
  INFO(png.string());
  REQUIRE(fs::is_regular_file(png));
  std::ifstream in(png, std::ios::binary);
  char signature[8] = {};
  in.read(signature, 8);
  CHECK(std::string(signature, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
  // An empty 800x700 matplotlib figure is about 5 KB; curves, labels and
  // titles make tens of KB.
  CHECK(fs::file_size(png) > 15'000);
}

/// True, said visibly as a skip, where python3 lacks numpy or matplotlib.
bool cannot_draw() {
  const std::string why = crvios::plot::plotting_unavailable();
  if (!why.empty()) MESSAGE("SKIPPED: " << why);
  return !why.empty();
}

std::string error_of(const crvios::plot::PlotOptions& o) {
  try {
    crvios::plot::plot_run(o);
  } catch (const std::exception& e) {
    return e.what();
  }
  FAIL_CHECK("plot_run did not throw");
  return "";
}

}  // namespace

TEST_CASE("crvios plot on a short msckf run: trajectory, errors and adaptation PNGs") {
  if (cannot_draw()) return;
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "plot";
  const fs::path data = dir / "data";
  crvios::test_support::render_preset(data, crvios::sim::Preset::Medium, 4.0, 3);
  const crvios::run::RunResult run = crvios::test_support::run_profile_text(crvios::test_support::kMsckfProfile, data, dir / "run");
  REQUIRE(run.summary.contains("ate_trans_rmse_m"));

  crvios::plot::PlotOptions o;
  o.run_dir = run.out_dir;
  o.out_dir = dir / "figures";
  fs::remove_all(o.out_dir);
  const crvios::plot::PlotResult r = crvios::plot::plot_run(o);
  REQUIRE(r.pngs.size() == 3);
  for (const char* name : {"trajectory.png", "errors.png", "adaptation.png"}) check_png(o.out_dir / name);
  CHECK(r.notes.empty());
  // The figures show the run's own evaluation: the ATE of summary.json.
  std::ifstream ate_file(o.out_dir / "ate.json");
  const nlohmann::json ate = nlohmann::json::parse(ate_file);
  CHECK(ate["alignment"] == "posyaw");
  CHECK(ate["trans_rmse_m"].get<double>() == doctest::Approx(run.summary["ate_trans_rmse_m"].get<double>()).epsilon(1e-12));
  CHECK(ate["matched"] == run.summary["ate_matched_poses"]);

  // Without ground truth: the estimate alone, no errors.png, and why.
  nlohmann::json summary;
  {
    std::ifstream in(run.out_dir / "summary.json");
    summary = nlohmann::json::parse(in);
  }
  summary["groundtruth"] = nullptr;
  std::ofstream(run.out_dir / "summary.json") << summary.dump(2);
  o.out_dir = dir / "figures_no_gt";
  fs::remove_all(o.out_dir);
  const crvios::plot::PlotResult no_gt = crvios::plot::plot_run(o);
  CHECK(no_gt.pngs.size() == 2);
  check_png(o.out_dir / "trajectory.png");
  check_png(o.out_dir / "adaptation.png");
  CHECK(!fs::exists(o.out_dir / "errors.png"));
  REQUIRE(no_gt.notes.size() == 1);
  CHECK(contains(no_gt.notes[0], "no ground truth"));

  // A ground truth named but gone: an error naming summary.json's key.
  summary["groundtruth"] = (dir / "gone.csv").string();
  std::ofstream(run.out_dir / "summary.json") << summary.dump(2);
  const std::string gone = error_of(o);
  CHECK(contains(gone, (run.out_dir / "summary.json").string() + ": key 'groundtruth': " + (dir / "gone.csv").string()));

  // A Python that cannot draw: said before any work, with the install command.
  o.python = (dir / "no-python3").string();
  CHECK(contains(error_of(o), "apt-get install python3"));
}

TEST_CASE("crvios plot on a folder that is not a run names the missing file") {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "plot_not_a_run";
  fs::create_directories(dir);
  crvios::plot::PlotOptions o;
  o.run_dir = dir;
  try {
    crvios::plot::plot_run(o);
    FAIL("no error");
  } catch (const crvios::InputError& e) {
    CHECK(contains(e.what(), (dir / "trajectory.tum").string() + ": missing file (expected a crvios run folder"));
  }
}

TEST_CASE("crvios plot refuses a summary.json nested too deep to parse, naming it") {
  if (cannot_draw()) return;
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "plot_deep_summary";
  fs::create_directories(dir);
  std::ofstream(dir / "trajectory.tum") << "";
  std::ofstream(dir / "frames.csv") << "";
  std::ofstream(dir / "summary.json") << "{\"groundtruth\": " << std::string(100000, '[') << std::string(100000, ']')
                                      << "}";
  crvios::plot::PlotOptions o;
  o.run_dir = dir;
  CHECK(error_of(o) == (dir / "summary.json").string() +
                           ": /groundtruth/0/0/0/0/0/0/0/…: JSON nested deeper than 64 levels (line 1, column 80)");
}
