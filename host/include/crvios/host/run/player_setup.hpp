// What `crvios run` and the ROS node (crvios_ros) both set up from a
// profile before playing: its plugins and the player's configuration.
#pragma once

#include <crvios/crvios.h>

#include "crvios/host/plugin_host/registry.hpp"
#include "crvios/host/profile/profile.hpp"
#include "crvios/host/run/player.hpp"
#include "crvios/host/run/profile_plugins.hpp"

namespace crvios::run {

/// create_profile_plugins, or InputError listing every issue.
ProfilePlugins create_profile_plugins_or_throw(const profile::Profile& profile, plugin_host::PluginRegistry& registry,
                                               const crvios_calibration& calibration);

/// Real time with the virtual clock (player.clock virtual, or auto with
/// resources.mode virtual).
bool plays_virtual_clock(const profile::Profile& profile);

/// The profile's player settings, the camera rate, and a reset's fresh
/// estimator from `registry` (which, like `calibration` and `profile`, must
/// outlive the config).
PlayerConfig make_player_config(const profile::Profile& profile, double frame_rate_hz,
                                plugin_host::PluginRegistry& registry, const crvios_calibration& calibration);

}  // namespace crvios::run
