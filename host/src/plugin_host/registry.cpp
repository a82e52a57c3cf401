#include "crvios/host/plugin_host/registry.hpp"

#include <boost/dll/runtime_symbol_info.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

#include "crvios/host/calibration.hpp"
#include "crvios/host/error.hpp"

namespace crvios::plugin_host {

namespace fs = std::filesystem;

namespace {

std::string canonical_dir(const std::string& dir) {
  std::error_code ec;
  const fs::path p = fs::canonical(dir, ec);
  return ec ? fs::absolute(dir).lexically_normal().string() : p.string();
}

std::vector<std::string> split_path_list(const char* value) {
  std::vector<std::string> out;
  if (value == nullptr) return out;
  std::stringstream in(value);
  std::string item;
  while (std::getline(in, item, ':'))
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

std::vector<std::string> PluginRegistry::default_search_path() {
  std::vector<std::string> dirs;
  boost::dll::fs::error_code ec;
  const boost::dll::fs::path exe = boost::dll::program_location(ec);
  if (!ec) dirs.push_back((fs::path(exe.string()).parent_path() / ".." / "lib" / "crvios" / "plugins").string());
  dirs.push_back(CRVIOS_PLUGIN_BUILD_DIR);
  dirs.push_back(CRVIOS_PLUGIN_INSTALL_DIR);
  for (const std::string& d : split_path_list(std::getenv("CRVIOS_PLUGIN_PATH"))) dirs.push_back(d);
  return dirs;
}

PluginRegistry::PluginRegistry(std::vector<std::string> extra_dirs, bool use_default_path) {
  if (use_default_path)
    for (const std::string& d : default_search_path()) add_directory(d);
  for (const std::string& d : extra_dirs) add_directory(d);
}

void PluginRegistry::add_directory(const std::string& dir) {
  if (dir.empty()) return;
  const std::string c = canonical_dir(dir);
  if (std::find(search_path_.begin(), search_path_.end(), c) == search_path_.end()) search_path_.push_back(c);
}

std::shared_ptr<PluginLibrary> PluginRegistry::open_file(const std::string& path) {
  const std::string c = canonical_dir(path);
  const auto it = libraries_.find(c);
  if (it != libraries_.end()) return it->second;
  auto lib = PluginLibrary::open(c);
  libraries_[c] = lib;
  return lib;
}

std::vector<ParamDescriptor> read_param_descriptors(const PluginLibrary& library, const PluginDescriptor& plugin) {
  std::vector<crvios_param_info> infos;
  if (plugin.kind == CRVIOS_KIND_ESTIMATOR) {
    const crvios_calibration calibration = Calibration::euroc().to_abi();
    infos = library.create_estimator(plugin.id, "{}", calibration).params();
  } else if (plugin.kind == CRVIOS_KIND_POLICY) {
    infos = library.create_policy(plugin.id, "{}").params();
  } else {
    throw PluginError("plugin '" + plugin.id + "' has unknown kind " + std::to_string(plugin.kind));
  }
  std::vector<ParamDescriptor> out;
  out.reserve(infos.size());
  for (const crvios_param_info& i : infos) out.push_back(to_descriptor(i));
  return out;
}

void PluginRegistry::discover(bool read_params) {
  plugins_.clear();
  failures_.clear();
  warnings_.clear();
  for (const std::string& dir : search_path_) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<std::string> files;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
      std::error_code fec;
      if (e.path().extension() == ".so" && e.is_regular_file(fec)) files.push_back(e.path().string());
    }
    std::sort(files.begin(), files.end());
    for (const std::string& file : files) {
      std::shared_ptr<PluginLibrary> lib;
      try {
        lib = open_file(file);
      } catch (const std::exception& e) {
        failures_.push_back({file, e.what()});
        continue;
      }
      std::vector<PluginDescriptor> descriptors;
      try {
        descriptors = lib->descriptors();
      } catch (const std::exception& e) {
        failures_.push_back({file, std::string("cannot read descriptors: ") + e.what()});
        continue;
      }
      for (const PluginDescriptor& d : descriptors) {
        if (d.id.empty()) {
          warnings_.push_back(file + ": a plugin with an empty id is ignored");
          continue;
        }
        if (const PluginInfo* first = find(d.id)) {
          warnings_.push_back("duplicate plugin id '" + d.id + "': " + lib->path() + " is ignored, " + first->path +
                              " is used (first on the search path)");
          continue;
        }
        PluginInfo info;
        info.id = d.id;
        info.name = d.name;
        info.version = d.version;
        info.vendor = d.vendor;
        info.description = d.description;
        info.kind = d.kind;
        info.path = lib->path();
        info.abi_version = lib->abi_version();
        if (read_params) {
          try {
            info.params = read_param_descriptors(*lib, d);
          } catch (const std::exception& e) {
            info.params_error = e.what();
          }
        }
        plugins_.push_back(std::move(info));
      }
    }
  }
}

const PluginInfo* PluginRegistry::find(const std::string& id) const {
  for (const PluginInfo& p : plugins_)
    if (p.id == id) return &p;
  return nullptr;
}

namespace {

std::string known_ids(const std::vector<PluginInfo>& plugins, uint32_t kind) {
  std::string out;
  for (const PluginInfo& p : plugins)
    if (p.kind == kind) out += (out.empty() ? "" : ", ") + p.id;
  return out.empty() ? "none" : out;
}

}  // namespace

EstimatorInstance PluginRegistry::create_estimator(const std::string& id, const std::string& config_json,
                                                   const crvios_calibration& calibration) {
  const PluginInfo* p = find(id);
  if (p == nullptr || p->kind != CRVIOS_KIND_ESTIMATOR) {
    std::string dirs;
    for (const std::string& d : search_path_) dirs += "\n  " + d;
    throw PluginError("no estimator plugin with id '" + id + "' (known estimators: " +
                      known_ids(plugins_, CRVIOS_KIND_ESTIMATOR) + "; searched:" + dirs + ")");
  }
  return open_file(p->path)->create_estimator(id, config_json, calibration);
}

PolicyInstance PluginRegistry::create_policy(const std::string& id, const std::string& config_json) {
  const PluginInfo* p = find(id);
  if (p == nullptr || p->kind != CRVIOS_KIND_POLICY) {
    std::string dirs;
    for (const std::string& d : search_path_) dirs += "\n  " + d;
    throw PluginError("no policy plugin with id '" + id + "' (known policies: " + known_ids(plugins_, CRVIOS_KIND_POLICY) +
                      "; searched:" + dirs + ")");
  }
  return open_file(p->path)->create_policy(id, config_json);
}

}  // namespace crvios::plugin_host
