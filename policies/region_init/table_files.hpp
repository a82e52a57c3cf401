// Where region_init finds its coefficient tables by name: a folder of
// <name>.json files (policies/region_init/tables in the source tree), copied
// beside the plugin library in the build tree and installed with it.
#pragma once

#include <string>
#include <vector>

namespace crvios::policies {

/// The tables folders of this plugin library, most specific first: the
/// build tree's and the install prefix's, both found from the folder the
/// library was loaded from (so an installed tree can be moved). Empty when
/// that folder cannot be determined.
std::vector<std::string> default_table_dirs();

/// Text of a table file. Throws sdk::ConfigError naming `path` (and
/// `config_path`, the config key that led to it) when it cannot be read.
std::string read_table_file(const std::string& path, const std::string& config_path);

}  // namespace crvios::policies
