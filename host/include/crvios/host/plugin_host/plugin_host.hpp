// Umbrella header of the plugin host: libraries, instances, registry.
#pragma once

#include "crvios/host/plugin_host/instances.hpp"
#include "crvios/host/plugin_host/plugin_library.hpp"
#include "crvios/host/plugin_host/registry.hpp"
