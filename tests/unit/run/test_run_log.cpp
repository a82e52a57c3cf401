// frames.csv / trajectory.tum / log.txt formatting and line flushing, progress text.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "crvios/host/run/progress.hpp"
#include "crvios/host/run/run_log.hpp"

namespace fs = std::filesystem;
using crvios::run::FrameRecord;

namespace {
std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}
size_t fields(const std::string& line) {
  size_t n = 1;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    if (c == ',' && !quoted) ++n;
  }
  return n;
}
}  // namespace

TEST_CASE("csv fields are quoted only when needed") {
  CHECK(crvios::run::csv_field("plain") == "plain");
  CHECK(crvios::run::csv_field("a,b") == "\"a,b\"");
  CHECK(crvios::run::csv_field("say \"hi\"") == "\"say \"\"hi\"\"\"");
}

TEST_CASE("the run log writes a header, one row per frame and the poses, each line flushed") {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "run_log";
  fs::create_directories(dir);
  crvios::run::RunLog log(dir);
  log.on_start({"frontend.max_features", "backend.max_iterations"});
  FrameRecord r;
  r.t_ns = 1403715273262142976;
  r.frame_index = 0;
  r.status = CRVIOS_TRACKING_OK;
  r.has_stats = true;
  r.stats.features_detected = 120;
  r.frame_cpu_ns = 4500000;
  r.param_values = {150, 5};
  r.diagnostics = "p.chi=50;p.delta=-10";
  log.on_frame(r);
  FrameRecord d;
  d.t_ns = r.t_ns + 50000000;
  d.frame_index = 1;
  d.outcome = crvios::run::FrameOutcome::Dropped;
  d.reason = "agility_dropper: low agility, alpha=0.1";
  d.param_values = {120, 5};
  d.changes = "frontend.max_features=120";
  d.has_resource = true;
  d.resource.core_usage_percent = 87.5;
  d.restart = "warm";  // the first frame a replacement instance got
  log.on_frame(d);
  crvios_state s{};
  s.t_ns = r.t_ns;
  s.p_w_i[0] = 1.5;
  s.q_w_i[3] = 2.0;  // normalized on output
  log.on_pose(s);
  s.p_w_i[1] = std::nan("");
  log.on_pose(s);  // refused: non-finite
  // Read back while the log is still open: every line is already on disk.
  const auto frames = lines_of(dir / "frames.csv");
  REQUIRE(frames.size() == 3);
  const size_t columns = fields(frames[0]);
  CHECK(columns == crvios::run::frame_log_leading_columns().size() + 2 +
                       crvios::run::frame_log_trailing_columns().size());
  CHECK(frames[0].find("t_ns,frame_index,outcome,reason,status,features_detected") == 0);
  CHECK(frames[0].find(",frontend.max_features,backend.max_iterations,changes,chi,") != std::string::npos);
  CHECK(fields(frames[1]) == columns);
  CHECK(fields(frames[2]) == columns);
  CHECK(frames[1].find("1403715273262142976,0,processed,,ok,120,") == 0);
  CHECK(frames[1].find(",4500000,") != std::string::npos);
  CHECK(frames[2].find(",dropped,\"agility_dropper: low agility, alpha=0.1\",initializing,") != std::string::npos);
  CHECK(frames[2].find(",120,5,frontend.max_features=120,87.5,") != std::string::npos);
  CHECK(frames[0].substr(frames[0].size() - 31) == ",diagnostics,restart,pose_first");
  CHECK(frames[1].back() == ',');  // no restart: empty
  CHECK(frames[2].substr(frames[2].size() - 6) == ",warm,");
  const auto poses = lines_of(dir / "trajectory.tum");
  REQUIRE(poses.size() == 1);
  std::istringstream pose(poses[0]);
  std::string t;
  double v[7];
  pose >> t >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5] >> v[6];
  CHECK(t == "1403715273.262142976");
  CHECK(v[0] == 1.5);
  CHECK(v[3] == 0);
  CHECK(v[6] == 1.0);
  CHECK(log.poses_written() == 1);
  const auto messages = lines_of(dir / "log.txt");
  REQUIRE(messages.size() == 1);
  CHECK(messages[0].find("non-finite pose") != std::string::npos);
}

TEST_CASE("the progress line shows frames, rate and ETA") {
  CHECK(crvios::run::Progress::line(50, 200, 5.0) == "frames 50/200 (25.0%)  10.0 frames/s  ETA 15 s");
  CHECK(crvios::run::Progress::line(7, 0, 2.0) == "frames 7  3.5 frames/s");
  // Not a terminal: inactive.
  std::FILE* f = std::tmpfile();
  crvios::run::Progress p(10, true, f);
  CHECK_FALSE(p.active());
  p.update(5);
  CHECK(std::ftell(f) == 0);
  std::fclose(f);
}

TEST_CASE("atomic file writes replace the file whole") {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "run_log";
  fs::create_directories(dir);
  crvios::run::write_file_atomically(dir / "s.json", "{\"a\": 1}\n");
  crvios::run::write_file_atomically(dir / "s.json", "{\"a\": 2}\n");
  CHECK(lines_of(dir / "s.json") == std::vector<std::string>{"{\"a\": 2}"});
  CHECK_FALSE(fs::exists(dir / "s.json.tmp"));
}
