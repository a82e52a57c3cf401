#include "crvios/host/profile/profile.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>

#include "crvios/host/error.hpp"
#include "profile/json_check.hpp"
#include "profile/suggest.hpp"

namespace crvios::profile {

using nlohmann::json;
namespace fs = std::filesystem;
using detail::Checker;
using detail::child_path;
using detail::describe;

std::string Issue::str() const {
  std::string out = file;
  if (!json_path.empty()) out += (out.empty() ? "" : ": ") + json_path;
  return out + (out.empty() ? "" : ": ") + message;
}

namespace {

const std::vector<std::string> kTopKeys = {"$schema", "name",          "description", "estimator", "policies",
                                           "resources", "player",     "dataset",     "plugin_dirs", "output",
                                           "divergence"};
const std::vector<std::string> kPluginKeys = {"plugin", "params", "config"};
const std::vector<std::string> kEstimatorKeys = {"plugin",    "params",              "config",
                                                 "isolation", "isolation_timeout_s", "warm_restart"};
const std::vector<std::string> kPlayerKeys = {"mode", "rate", "queue_size", "clock", "pose_first", "pose_deadline_ms",
                                            "queue_full"};
const std::vector<std::string> kDatasetKeys = {"cameras", "topics"};
const std::vector<std::string> kTopicKeys = {"cam0", "cam1", "imu", "groundtruth"};
const std::vector<std::string> kDivergenceKeys = {"enabled",          "action",               "max_speed_mps",
                                                  "step_tolerance_m", "max_position_sigma_m", "max_resets"};
const std::vector<std::string> kOutputKeys = {"progress"};

const std::regex& id_pattern() {
  static const std::regex re("[a-z0-9_.-]+");
  return re;
}
const std::regex& name_pattern() {
  static const std::regex re("[A-Za-z0-9_.+-]+");
  return re;
}

PluginSection parse_plugin(Checker& check, const json& j, const std::string& path,
                           const std::vector<std::string>& keys = kPluginKeys) {
  PluginSection section;
  section.json_path = path;
  if (!check.object(j, path, keys, {"plugin"})) return section;
  if (auto id = check.string(j, path, "plugin")) {
    if (!std::regex_match(*id, id_pattern()))
      check.error(child_path(path, "plugin"),
                  "expected a plugin id of [a-z0-9_.-]+, found " + describe(j.at("plugin")));
    section.plugin = *id;
  }
  if (j.contains("params")) {
    const std::string params_path = child_path(path, "params");
    const json& params = j.at("params");
    if (!params.is_object()) {
      check.error(params_path, "expected an object {\"parameter.id\": number, ...}, found " + describe(params));
    } else {
      for (const auto& [id, value] : params.items()) {
        if (!value.is_number()) {
          check.error(child_path(params_path, id), "expected a number, found " + describe(value));
          continue;
        }
        section.params[id] = value.get<double>();
      }
    }
  }
  if (j.contains("config")) {
    const json& config = j.at("config");
    if (!config.is_object())
      check.error(child_path(path, "config"), "expected an object (given to the plugin as JSON text), found " +
                                                  describe(config));
    else
      section.config_json = config.dump();
  }
  return section;
}

void parse_isolation(Checker& check, const json& j, IsolationSettings& out) {
  const std::string path = "/estimator";
  if (!j.is_object()) return;  // parse_plugin said so
  if (auto mode = check.choice(j, path, "isolation", {"in_process", "process"}))
    out.mode = *mode == "process" ? Isolation::Process : Isolation::InProcess;
  if (auto t = check.number(j, path, "isolation_timeout_s", 0.0, 3600.0, /*min_exclusive=*/true)) out.timeout_s = *t;
  if (auto warm = check.boolean(j, path, "warm_restart")) out.warm_restart = *warm;
}

void parse_player(Checker& check, const json& j, PlayerSettings& out) {
  const std::string path = "/player";
  if (!check.object(j, path, kPlayerKeys)) return;
  if (auto mode = check.choice(j, path, "mode", {"offline", "realtime"}))
    out.mode = *mode == "realtime" ? PlayerMode::Realtime : PlayerMode::Offline;
  if (auto rate = check.number(j, path, "rate", 0.0, 1000.0, /*min_exclusive=*/true)) out.rate = *rate;
  if (auto q = check.integer(j, path, "queue_size", 1, 10000)) out.queue_size = static_cast<size_t>(*q);
  if (auto clock = check.choice(j, path, "clock", {"auto", "wall", "virtual"}))
    out.clock = *clock == "wall" ? PlayerClock::Wall : *clock == "virtual" ? PlayerClock::Virtual : PlayerClock::Auto;
  if (auto first = check.choice(j, path, "pose_first", {"off", "late", "always"}))
    out.pose_first = *first == "late" ? PoseFirst::Late : *first == "always" ? PoseFirst::Always : PoseFirst::Off;
  if (auto d = check.number(j, path, "pose_deadline_ms", 0.0, 60000.0)) out.pose_deadline_ms = *d;
  if (auto full = check.choice(j, path, "queue_full", {"lose_newest", "ask_oldest"}))
    out.queue_full = *full == "ask_oldest" ? QueueFull::AskOldest : QueueFull::LoseNewest;
}

void parse_divergence(Checker& check, const json& j, DivergenceSettings& out) {
  const std::string path = "/divergence";
  if (!check.object(j, path, kDivergenceKeys)) return;
  if (auto enabled = check.boolean(j, path, "enabled")) out.enabled = *enabled;
  if (auto action = check.choice(j, path, "action", {"stop", "reset"}))
    out.action = *action == "reset" ? DivergenceAction::Reset : DivergenceAction::Stop;
  if (auto v = check.number(j, path, "max_speed_mps", 0.0, 1e5, /*min_exclusive=*/true)) out.max_speed_mps = *v;
  if (auto v = check.number(j, path, "step_tolerance_m", 0.0, 1e6)) out.step_tolerance_m = *v;
  if (auto v = check.number(j, path, "max_position_sigma_m", 0.0, 1e9, /*min_exclusive=*/true))
    out.max_position_sigma_m = *v;
  if (auto v = check.integer(j, path, "max_resets", 0, 100000)) out.max_resets = static_cast<int>(*v);
}

void parse_topics(Checker& check, const json& j, DatasetTopics& out) {
  const std::string path = "/dataset/topics";
  if (!check.object(j, path, kTopicKeys)) return;
  auto topic = [&](const char* key, std::string& value, bool may_be_empty) {
    const auto name = check.string(j, path, key);
    if (!name) return;
    // ROS names: a leading '/' (global, as rosbag stores them), then
    // [A-Za-z0-9_/]; anything else is no topic a bag can hold.
    static const std::regex kTopic("/[A-Za-z0-9_/]*[A-Za-z0-9_]");
    if ((!may_be_empty || !name->empty()) && !std::regex_match(*name, kTopic)) {
      check.error(child_path(path, key), "expected a global ROS topic name such as \"/cam0/image_raw\"" +
                                             std::string(may_be_empty ? " (or \"\" for EuRoC's ground truth topics)" : "") +
                                             ", found " + describe(j.at(key)));
      return;
    }
    value = *name;
  };
  topic("cam0", out.cam0, false);
  topic("cam1", out.cam1, false);
  topic("imu", out.imu, false);
  topic("groundtruth", out.groundtruth, true);
}

void parse_document(Checker& check, const json& j, const fs::path& base_dir, Profile& p) {
  if (!check.object(j, "", kTopKeys, {"name", "estimator"})) return;
  if (auto name = check.string(j, "", "name")) {
    if (!std::regex_match(*name, name_pattern()))
      check.error("/name", "expected a non-empty name of [A-Za-z0-9_.+-] (it names the run folder), found " +
                               describe(j.at("name")));
    p.name = *name;
  }
  if (auto d = check.string(j, "", "description")) p.description = *d;
  check.string(j, "", "$schema");
  if (j.contains("estimator")) {
    p.estimator = parse_plugin(check, j.at("estimator"), "/estimator", kEstimatorKeys);
    parse_isolation(check, j.at("estimator"), p.isolation);
  }
  if (j.contains("policies")) {
    const json& policies = j.at("policies");
    if (!policies.is_array()) {
      check.error("/policies", "expected an array of {\"plugin\": ..., \"params\": ..., \"config\": ...}, found " +
                                   describe(policies));
    } else {
      for (size_t i = 0; i < policies.size(); ++i)
        p.policies.push_back(parse_plugin(check, policies.at(i), child_path("/policies", i)));
    }
  }
  if (j.contains("resources")) {
    const json& r = j.at("resources");
    if (!r.is_object()) {
      check.error("/resources", "expected an object, found " + describe(r));
    } else {
      try {
        p.resources = resources::parse_resource_settings(r, check.file(), "/resources");
      } catch (const InputError& e) {
        // Its message already names the file and the path.
        check.error("", e.what());
      }
    }
  }
  if (j.contains("player")) parse_player(check, j.at("player"), p.player);
  if (j.contains("divergence")) parse_divergence(check, j.at("divergence"), p.divergence);
  if (j.contains("dataset") && check.object(j.at("dataset"), "/dataset", kDatasetKeys)) {
    if (auto c = check.integer(j.at("dataset"), "/dataset", "cameras", 1, 2)) p.dataset.cameras = static_cast<int>(*c);
    if (j.at("dataset").contains("topics")) parse_topics(check, j.at("dataset").at("topics"), p.dataset.topics);
  }
  if (j.contains("plugin_dirs")) {
    const json& dirs = j.at("plugin_dirs");
    if (!dirs.is_array()) {
      check.error("/plugin_dirs", "expected an array of folder names, found " + describe(dirs));
    } else {
      for (size_t i = 0; i < dirs.size(); ++i) {
        if (!dirs.at(i).is_string() || dirs.at(i).get<std::string>().empty()) {
          check.error(child_path("/plugin_dirs", i), "expected a non-empty folder name, found " + describe(dirs.at(i)));
          continue;
        }
        const fs::path dir(dirs.at(i).get<std::string>());
        p.plugin_dirs.push_back(dir.is_absolute() ? dir : (base_dir / dir).lexically_normal());
      }
    }
  }
  if (j.contains("output") && check.object(j.at("output"), "/output", kOutputKeys)) {
    if (auto progress = check.boolean(j.at("output"), "/output", "progress")) p.output.progress = *progress;
  }
}

}  // namespace

json Profile::resolved() const {
  auto plugin_json = [](const PluginSection& s) {
    json params = json::object();
    for (const auto& [id, value] : s.params) params[id] = value;
    return json{{"plugin", s.plugin}, {"params", params}, {"config", json::parse(s.config_json)}};
  };
  json out;
  out["name"] = name;
  out["description"] = description;
  out["estimator"] = plugin_json(estimator);
  out["estimator"]["isolation"] = isolation.mode == Isolation::Process ? "process" : "in_process";
  out["estimator"]["isolation_timeout_s"] = isolation.timeout_s;
  out["estimator"]["warm_restart"] = isolation.warm_restart;
  out["policies"] = json::array();
  for (const auto& policy : policies) out["policies"].push_back(plugin_json(policy));
  out["resources"] = source.is_object() && source.contains("resources") ? source.at("resources") : json::object();
  out["player"] = {{"mode", player.mode == PlayerMode::Realtime ? "realtime" : "offline"},
                   {"rate", player.rate},
                   {"queue_size", player.queue_size},
                   {"clock", player.clock == PlayerClock::Wall      ? "wall"
                             : player.clock == PlayerClock::Virtual ? "virtual"
                                                                    : "auto"},
                   {"pose_first", player.pose_first == PoseFirst::Late     ? "late"
                                  : player.pose_first == PoseFirst::Always ? "always"
                                                                           : "off"},
                   {"pose_deadline_ms", player.pose_deadline_ms},
                   {"queue_full", player.queue_full == QueueFull::AskOldest ? "ask_oldest" : "lose_newest"}};
  out["divergence"] = {{"enabled", divergence.enabled},
                       {"action", divergence.action == DivergenceAction::Reset ? "reset" : "stop"},
                       {"max_speed_mps", divergence.max_speed_mps},
                       {"step_tolerance_m", divergence.step_tolerance_m},
                       {"max_position_sigma_m", divergence.max_position_sigma_m},
                       {"max_resets", divergence.max_resets}};
  out["dataset"] = {{"cameras", dataset.cameras},
                    {"topics",
                     {{"cam0", dataset.topics.cam0},
                      {"cam1", dataset.topics.cam1},
                      {"imu", dataset.topics.imu},
                      {"groundtruth", dataset.topics.groundtruth}}}};
  out["plugin_dirs"] = json::array();
  for (const auto& d : plugin_dirs) out["plugin_dirs"].push_back(d.string());
  out["output"] = {{"progress", output.progress}};
  return out;
}

std::vector<Issue> check_profile_text(const std::string& text, const std::string& file, const fs::path& base_dir,
                                      Profile& out) {
  std::vector<Issue> issues;
  out = Profile{};
  out.file = file;
  if (text.size() > kMaxProfileBytes) {
    issues.push_back(Issue{file, "", "larger than " + std::to_string(kMaxProfileBytes >> 20) +
                                         " MiB, the most a profile may be (profiles are a few KB)"});
    return issues;
  }
  auto j = detail::parse_json_text(text, file, issues);
  if (!j) return issues;
  out.source = *j;
  Checker check(file, issues);
  parse_document(check, *j, base_dir, out);
  return issues;
}

Profile parse_profile_text(const std::string& text, const std::string& file, const fs::path& base_dir) {
  Profile p;
  const auto issues = check_profile_text(text, file, base_dir, p);
  if (!issues.empty()) {
    std::string message = "profile " + file + " has " + std::to_string(issues.size()) +
                          (issues.size() == 1 ? " problem:" : " problems:");
    for (const auto& issue : issues) message += "\n  " + issue.str();
    throw InputError(message);
  }
  return p;
}

std::string read_profile_file(const fs::path& file) {
  std::error_code ec;
  if (fs::is_directory(file, ec)) throw InputError(file.string() + ": is a folder, expected a profile .json file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open profile (" + std::strerror(errno) + ")");
  std::string text;
  char chunk[1 << 16];
  while (text.size() <= kMaxProfileBytes && in.read(chunk, sizeof chunk)) text.append(chunk, sizeof chunk);
  if (in.bad()) throw InputError(file.string() + ": cannot read profile (" + std::strerror(errno) + ")");
  if (text.size() <= kMaxProfileBytes) text.append(chunk, static_cast<size_t>(in.gcount()));
  if (text.size() > kMaxProfileBytes + 1) text.resize(kMaxProfileBytes + 1);
  return text;
}

Profile load_profile(const fs::path& file) {
  const std::string text = read_profile_file(file);
  std::error_code ec;
  const fs::path absolute = fs::absolute(file, ec);
  Profile p = parse_profile_text(text, file.string(), (ec ? file : absolute).parent_path());
  p.file = file;
  return p;
}

void apply_override(Profile& profile, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == assignment.size())
    throw InputError("--set " + assignment + ": expected id=value or policy:id=value");
  // The id becomes a key of the profile written to the run folder, whose
  // JSON writer throws on text that is not UTF-8: the run would fail late,
  // with the json library's message (tests/fuzz/corpus/profile/regression-*).
  try {
    (void)json(assignment).dump();
  } catch (const json::type_error&) {
    throw InputError("--set " + json(assignment).dump(-1, ' ', false, json::error_handler_t::replace) +
                     ": not valid UTF-8 text; expected id=value or policy:id=value");
  }
  std::string target = assignment.substr(0, eq);
  const std::string value_text = assignment.substr(eq + 1);
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(value_text.c_str(), &end);
  if (end == value_text.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(value))
    throw InputError("--set " + assignment + ": expected a finite number after '=', found '" + value_text + "'");
  PluginSection* section = &profile.estimator;
  json* params = nullptr;
  const size_t colon = target.find(':');
  if (colon != std::string::npos) {
    const std::string policy_id = target.substr(0, colon);
    target = target.substr(colon + 1);
    section = nullptr;
    std::vector<std::string> ids;
    for (size_t i = 0; i < profile.policies.size(); ++i) {
      ids.push_back(profile.policies[i].plugin);
      if (profile.policies[i].plugin == policy_id && section == nullptr) {
        section = &profile.policies[i];
        params = &profile.source["policies"][i]["params"];
      }
    }
    if (section == nullptr)
      throw InputError("--set " + assignment + ": the profile has no policy '" + policy_id + "'" +
                       detail::did_you_mean(policy_id, ids) + " (its policies: " +
                       (ids.empty() ? std::string("none") : detail::join(ids)) + ")");
  } else {
    params = &profile.source["estimator"]["params"];
  }
  if (target.empty()) throw InputError("--set " + assignment + ": empty parameter id");
  section->params[target] = value;
  (*params)[target] = value;
}

}  // namespace crvios::profile
