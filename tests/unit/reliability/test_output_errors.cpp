// A disk that fills while a run writes: emulated with a file size limit
// (RLIMIT_FSIZE, SIGXFSZ ignored as the crvios executable does), so that a
// write fails part-way through a line exactly as on a full disk.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <sys/resource.h>

#include <algorithm>
#include <csignal>
#include <fstream>

#include "crvios/host/error.hpp"
#include "crvios/host/profile/profile.hpp"
#include "crvios/host/run/run.hpp"
#include "crvios/host/run/run_log.hpp"
#include "fixture.hpp"

namespace t = crvios::test;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// Limits the size of every file this process writes while it lives.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    previous_signal_ = std::signal(SIGXFSZ, SIG_IGN);
    getrlimit(RLIMIT_FSIZE, &previous_);
    rlimit limit = previous_;
    limit.rlim_cur = bytes;
    REQUIRE(setrlimit(RLIMIT_FSIZE, &limit) == 0);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &previous_);
    std::signal(SIGXFSZ, previous_signal_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit previous_{};
  void (*previous_signal_)(int) = nullptr;
};

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("a line that does not fit is cut off again; every later write fails too") {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "reliability" / "line_file";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string line(99, 'x');  // 100 bytes with its newline
  size_t written = 0;
  std::string error;
  {
    crvios::run::LineFile file(dir / "out.txt");
    FileSizeLimit limit(1050);
    try {
      for (int i = 0; i < 20; ++i) {
        file.write_line(line);
        ++written;
      }
    } catch (const crvios::OutputError& e) {
      error = e.what();
    }
    CHECK_THROWS_AS(file.write_line("later"), crvios::OutputError);
    CHECK(file.lines() == written);
  }
  CHECK(written == 10);
  CHECK(contains(error, "out.txt: write failed ("));
  CHECK(contains(error, "after 10 complete lines"));
  CHECK(fs::file_size(dir / "out.txt") == 1000);
  const std::string bytes = t::read_bytes((dir / "out.txt").string());
  CHECK(bytes.back() == '\n');
}

TEST_CASE("a run whose outputs stop fitting stops with an error; every row written before stays whole") {
  const t::TestSet set = t::make_test_set("disk_full", 60);
  const json profile_json = {{"name", "disk-full"},
                             {"estimator", {{"plugin", "diverging"}, {"config", json::object()}}},
                             {"plugin_dirs", {CRVIOS_TEST_BROKEN_PLUGIN_DIR}},
                             {"output", {{"progress", false}}}};
  const crvios::profile::Profile profile =
      crvios::profile::parse_profile_text(profile_json.dump(), "disk_full.json", set.root);
  crvios::run::RunOptions options;
  options.dataset = set.root;
  options.out_dir = fs::path(CRVIOS_TEST_TMP_DIR) / "reliability" / "run_disk_full";
  options.progress = false;
  options.partial_summary_period_s = 0;  // a summary at every frame: its writes fail too
  fs::remove_all(options.out_dir);
  std::string error;
  {
    FileSizeLimit limit(3000);
    try {
      crvios::run::run_profile(profile, options);
    } catch (const crvios::OutputError& e) {
      error = e.what();
    }
  }
  REQUIRE(!error.empty());
  CHECK(contains(error, "trajectory.tum: write failed"));
  CHECK(contains(error, "the run stopped after"));
  for (const char* name : {"frames.csv", "trajectory.tum"}) {
    const std::string bytes = t::read_bytes((options.out_dir / name).string());
    REQUIRE(!bytes.empty());
    CHECK(bytes.back() == '\n');
  }
  const auto rows = t::read_lines((options.out_dir / "frames.csv").string());
  REQUIRE(rows.size() > 2);
  const auto fields = [](const std::string& row) { return std::count(row.begin(), row.end(), ','); };
  for (const auto& row : rows) CHECK(fields(row) == fields(rows.front()));
  // The last summary that could be written whole is there, never half a one.
  std::ifstream in(options.out_dir / "summary.json");
  const json summary = json::parse(in);
  CHECK(summary["complete"] == false);
  CHECK(summary["status"] == "stopped_output_error");
  CHECK(contains(summary["error"].get<std::string>(), "trajectory.tum: write failed (File too large) after 28 complete lines"));
  CHECK(summary["frames_total"] == 28);
  CHECK(t::read_lines((options.out_dir / "trajectory.tum").string()).size() == 28);
  CHECK(!fs::exists(options.out_dir / "summary.json.tmp"));
}
