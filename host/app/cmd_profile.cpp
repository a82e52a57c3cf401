// crvios profile check PROFILE.json: validates a profile (structure, types,
// ranges, and the plugins' parameters after loading them) and explains
// every problem.
#include <iostream>

#include "command.hpp"
#include "crvios/host/calibration.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/profile/profile.hpp"
#include "crvios/host/run/profile_plugins.hpp"

namespace {

struct CheckArgs {
  std::string profile;
  std::vector<std::string> sets;
};

int check_command(const CheckArgs& args) {
  namespace fs = std::filesystem;
  const std::string text = crvios::profile::read_profile_file(args.profile);
  crvios::profile::Profile profile;
  std::error_code ec;
  const fs::path absolute = fs::absolute(args.profile, ec);
  std::vector<crvios::profile::Issue> issues =
      crvios::profile::check_profile_text(text, args.profile, absolute.parent_path(), profile);
  if (issues.empty()) {
    for (const auto& s : args.sets) crvios::profile::apply_override(profile, s);
    crvios::Calibration calibration = crvios::Calibration::euroc();
    calibration.cameras.resize(std::min<size_t>(calibration.cameras.size(), static_cast<size_t>(profile.dataset.cameras)));
    crvios::plugin_host::PluginRegistry registry = crvios::run::make_registry(profile);
    crvios::run::create_profile_plugins(profile, registry, calibration.to_abi(), issues);
  }
  if (!issues.empty()) {
    std::cerr << args.profile << ": " << issues.size() << (issues.size() == 1 ? " problem\n" : " problems\n");
    for (const auto& issue : issues) std::cerr << "  " << issue.str() << "\n";
    return 2;
  }
  std::cout << args.profile << ": ok (profile '" << profile.name << "': estimator " << profile.estimator.plugin
            << ", " << profile.policies.size() << (profile.policies.size() == 1 ? " policy" : " policies") << ")\n";
  return 0;
}

}  // namespace

CRVIOS_COMMAND(40, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* profile = app.add_subcommand("profile", "Work with profiles");
  profile->require_subcommand(1);
  CLI::App* check = profile->add_subcommand("check", "Validate a profile and explain every problem");
  check->add_option("profile", args->profile, "Profile JSON file")->required();
  check->add_option("--set", args->sets, "Override as for crvios run (id=value or policy:id=value)");
  return [args] { return check_command(*args); };
});
