#include "crvios/host/run/player_setup.hpp"

#include "crvios/host/error.hpp"

#include <cmath>

namespace crvios::run {

ProfilePlugins create_profile_plugins_or_throw(const profile::Profile& profile, plugin_host::PluginRegistry& registry,
                                               const crvios_calibration& calibration) {
  std::vector<profile::Issue> issues;
  ProfilePlugins plugins = create_profile_plugins(profile, registry, calibration, issues);
  if (!issues.empty()) {
    std::string message = "profile " + profile.file.string() + " cannot run:";
    for (const auto& i : issues) message += "\n  " + i.str();
    throw InputError(message);
  }
  return plugins;
}

bool plays_virtual_clock(const profile::Profile& profile) {
  return profile.player.mode == profile::PlayerMode::Realtime &&
         (profile.player.clock == profile::PlayerClock::Virtual ||
          (profile.player.clock == profile::PlayerClock::Auto && profile.resources.mode == resources::Mode::Virtual));
}

PlayerConfig make_player_config(const profile::Profile& profile, double frame_rate_hz,
                                plugin_host::PluginRegistry& registry, const crvios_calibration& calibration) {
  PlayerConfig config;
  config.mode = profile.player.mode;
  config.rate = profile.player.rate;
  config.queue_size = profile.player.queue_size;
  config.frame_rate_hz = frame_rate_hz;
  config.virtual_clock = plays_virtual_clock(profile);
  config.pose_first = profile.player.pose_first;
  config.queue_full = profile.player.queue_full;
  config.pose_deadline_ns = std::llround(profile.player.pose_deadline_ms * 1e6);
  config.divergence = profile.divergence;
  config.warm_restart = profile.isolation.warm_restart;
  config.make_estimator = [&profile, &registry, &calibration] {
    return create_profile_estimator(profile, registry, calibration);
  };
  return config;
}

}  // namespace crvios::run
