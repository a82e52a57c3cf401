#include "table_files.hpp"

#include <crvios/sdk/plugin.hpp>

#include <dlfcn.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace crvios::policies {

std::vector<std::string> default_table_dirs() {
  Dl_info info{};
  // Any function of this library locates it: the plugin .so when loaded by
  // the host, the executable when the logic is linked into a test.
  if (dladdr(reinterpret_cast<void*>(&default_table_dirs), &info) == 0 || info.dli_fname == nullptr) return {};
  std::string lib_dir = info.dli_fname;
  const size_t slash = lib_dir.rfind('/');
  lib_dir = slash == std::string::npos ? "." : lib_dir.substr(0, slash);
  auto normal = [](const std::string& path) { return std::filesystem::path(path).lexically_normal().string(); };
  std::vector<std::string> dirs{normal(lib_dir + "/" CRVIOS_REGION_TABLES_FROM_BUILD_PLUGIN_DIR)};
  const std::string installed = normal(lib_dir + "/" CRVIOS_REGION_TABLES_FROM_INSTALL_PLUGIN_DIR);
  if (installed != dirs[0]) dirs.push_back(installed);
  return dirs;
}

std::string read_table_file(const std::string& path, const std::string& config_path) {
  std::ifstream f(path);
  if (!f) throw sdk::ConfigError("region_init config " + config_path + ": cannot read table file " + path + ": " +
                                 std::strerror(errno));
  std::ostringstream text;
  text << f.rdbuf();
  return text.str();
}

}  // namespace crvios::policies
