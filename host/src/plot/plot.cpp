#include "crvios/host/plot/plot.hpp"

#include "crvios/core/json/nesting.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/eval/ate.hpp"
#include "crvios/host/eval/report.hpp"
#include "crvios/host/eval/trajectory.hpp"

#include <boost/dll/runtime_symbol_info.hpp>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

extern char** environ;

namespace crvios::plot {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// Runs argv without a shell (paths may hold spaces or quotes); its output
/// goes where ours goes, with stdout optionally silenced. The exit status,
/// or -1 when it could not be started.
int run_program(const std::vector<std::string>& args, bool quiet) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  }
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

void require_file(const fs::path& p, const std::string& what) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) throw InputError::at(p.string(), 0, "missing file (expected " + what + ")");
}

json read_summary(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError::at(path.string(), 0, "cannot open (expected the run's summary.json)");
  std::ostringstream text;
  text << in.rdbuf();
  if (const auto deep = core::find_json_too_deep(text.str())) throw InputError::at(path.string(), 0, deep->str());
  try {
    return json::parse(text.str());
  } catch (const json::exception& e) {
    throw InputError::at(path.string(), 0, std::string("not valid JSON: ") + e.what());
  }
}

/// The ground truth the run was scored against, or none (with the reason in notes).
std::optional<fs::path> groundtruth_of(const PlotOptions& o, const fs::path& summary_path,
                                       std::vector<std::string>& notes) {
  if (o.groundtruth) {
    require_file(*o.groundtruth, "ground truth: EuRoC csv or TUM");
    return o.groundtruth;
  }
  std::error_code ec;
  if (!fs::is_regular_file(summary_path, ec)) {
    notes.push_back(summary_path.string() + " is absent: no ground truth known (give one with --groundtruth)");
    return std::nullopt;
  }
  const json summary = read_summary(summary_path);
  const auto gt = summary.find("groundtruth");
  if (gt == summary.end() || !gt->is_string()) {
    notes.push_back("the run had no ground truth (" + summary_path.string() +
                    " \"groundtruth\" is null): only the estimate is drawn; give one with --groundtruth");
    return std::nullopt;
  }
  const fs::path path = gt->get<std::string>();
  if (!fs::is_regular_file(path, ec))
    throw InputError::at(summary_path.string(), 0,
                         "key 'groundtruth': " + path.string() +
                             " is not a file from here (a relative path is relative to where the run was "
                             "started); give the ground truth with --groundtruth");
  return path;
}

}  // namespace

std::string plotting_unavailable(const std::string& python) {
  if (access(python.c_str(), X_OK) != 0)
    return python + " is not an executable: install Python 3 with numpy and matplotlib "
                    "(apt-get install python3 python3-numpy python3-matplotlib)";
  if (run_program({python, "-c", "import numpy, matplotlib"}, true) != 0)
    return python + " cannot import numpy and matplotlib: apt-get install python3-numpy python3-matplotlib";
  return "";
}

fs::path find_scripts_dir() {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("CRVIOS_SCRIPTS_DIR"); env != nullptr && *env != '\0') candidates.emplace_back(env);
  boost::system::error_code ec;
  const boost::dll::fs::path exe = boost::dll::program_location(ec);
  if (!ec) candidates.push_back(fs::path(exe.string()).parent_path() / ".." / "share" / "crvios" / "scripts");
  candidates.push_back(fs::path(CRVIOS_SOURCE_DIR) / "scripts");
  std::string looked;
  for (const fs::path& dir : candidates) {
    std::error_code fec;
    if (fs::is_regular_file(dir / "plot_run.py", fec)) return dir.lexically_normal();
    looked += "\n  " + dir.lexically_normal().string();
  }
  throw std::runtime_error("plot_run.py not found; looked in (set CRVIOS_SCRIPTS_DIR to the folder):" + looked);
}

PlotResult plot_run(const PlotOptions& o) {
  PlotResult result;
  const fs::path trajectory = o.run_dir / "trajectory.tum";
  require_file(trajectory, "a crvios run folder: trajectory.tum, frames.csv, summary.json");
  require_file(o.run_dir / "frames.csv", "a crvios run folder: trajectory.tum, frames.csv, summary.json");
  // Checked before the evaluation so that a missing matplotlib is said at
  // once, not after work that is then thrown away.
  const std::string unavailable = plotting_unavailable(o.python);
  if (!unavailable.empty()) throw std::runtime_error("cannot draw: " + unavailable);
  const std::optional<fs::path> gt = groundtruth_of(o, o.run_dir / "summary.json", result.notes);

  const fs::path out = o.out_dir.empty() ? o.run_dir : o.out_dir;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw InputError(out.string() + ": cannot create the output folder (" + ec.message() + ")");

  const fs::path scripts = o.scripts_dir.empty() ? find_scripts_dir() : o.scripts_dir;

  std::vector<std::string> args = {o.python, (scripts / "plot_run.py").string(), "--run", o.run_dir.string(),
                                   "--out", out.string()};
  if (gt) {
    // As summary.json's ATE: repeated stamps kept, posyaw.
    eval::ReadOptions read_options;
    read_options.allow_equal_times = true;
    const eval::Trajectory gt_traj = eval::read_trajectory(gt->string(), read_options);
    const eval::Trajectory est = eval::read_trajectory(trajectory.string(), read_options);
    const eval::AteResult ate = eval::compute_ate(gt_traj, est, eval::Alignment::PosYaw);
    eval::write_tum((out / "aligned.tum").string(), ate.aligned_est);
    eval::write_errors_csv((out / "errors.csv").string(), ate);
    std::ofstream ate_file(out / "ate.json");
    ate_file << eval::to_json(ate).dump(2) << "\n";
    ate_file.close();
    if (!ate_file) throw InputError::at((out / "ate.json").string(), 0, "write failed");
    args.insert(args.end(), {"--gt", gt->string(), "--aligned", (out / "aligned.tum").string(), "--errors",
                             (out / "errors.csv").string(), "--ate", (out / "ate.json").string()});
  }
  const int status = run_program(args, false);
  if (status != 0)
    throw std::runtime_error((scripts / "plot_run.py").string() + " failed (exit status " + std::to_string(status) +
                             "); its message is above");
  for (const char* name : {"trajectory.png", "errors.png", "adaptation.png"}) {
    if (!gt && std::string(name) == "errors.png") continue;
    const fs::path png = out / name;
    if (!fs::is_regular_file(png, ec))
      throw std::runtime_error((scripts / "plot_run.py").string() + " exited 0 but did not write " + png.string());
    result.pngs.push_back(png);
  }
  return result;
}

}  // namespace crvios::plot
