#include "crvios/host/plugin_host/plugin_library.hpp"

#include <boost/dll/shared_library.hpp>
#include <dlfcn.h>

#include <condition_variable>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>

#include "crvios/host/error.hpp"
#include "crvios/host/plugin_host/instances.hpp"

namespace crvios::plugin_host {

namespace {

std::mutex& sink_mutex() {
  static std::mutex m;
  return m;
}
PluginLogSink& sink() {
  static PluginLogSink s;
  return s;
}

const char* level_name(uint32_t level) {
  switch (level) {
    case CRVIOS_LOG_DEBUG: return "debug";
    case CRVIOS_LOG_INFO: return "info";
    case CRVIOS_LOG_WARNING: return "warning";
    case CRVIOS_LOG_ERROR: return "error";
    default: return "log";
  }
}

void emit_log(uint32_t level, const std::string& library, const std::string& message) {
  std::lock_guard<std::mutex> lock(sink_mutex());
  if (sink()) {
    sink()(level, library, message);
    return;
  }
  if (level == CRVIOS_LOG_DEBUG) return;
  std::cerr << "crvios: [" << level_name(level) << "] " << std::filesystem::path(library).filename().string() << ": "
            << message << "\n";
}

std::string canonical_path(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::canonical(path, ec);
  return ec ? std::filesystem::absolute(path).lexically_normal().string() : p.string();
}

// Process-wide table of loaded libraries, so that one file is loaded (and
// init called) once however many registries open it.
struct LoadedTable {
  std::mutex mutex;
  std::condition_variable closed;
  std::map<std::string, std::weak_ptr<PluginLibrary>> by_path;
};
LoadedTable& loaded() {
  static LoadedTable* table = new LoadedTable;  // leaked on purpose: used from static destructors
  return *table;
}

std::string dl_reason(const std::exception& e) {
  const std::string what = e.what();
  const std::string marker = "dlerror system message: ";
  const size_t at = what.find(marker);
  if (at == std::string::npos) return what;
  std::string reason = what.substr(at + marker.size());
  if (!reason.empty() && reason.back() == ')') reason.pop_back();
  return reason;
}

}  // namespace

struct PluginLibrary::Impl {
  std::string path;
  boost::dll::shared_library library;
  crvios_entry_fn entry = nullptr;
  const crvios_library* table = nullptr;
  crvios_host host{};
  bool initialized = false;
};

namespace {

void host_log(const crvios_host* host, uint32_t level, const char* message) {
  const auto* impl = host ? static_cast<const PluginLibrary::Impl*>(host->host_data) : nullptr;
  emit_log(level, impl ? impl->path : std::string("?"), message ? message : "(null message)");
}

const void* host_extension(const crvios_host*, const char*) { return nullptr; }

void check_table(const std::string& path, const crvios_library* t, uint32_t spoken) {
  const auto fail = [&](const std::string& why) { throw PluginError(path + ": invalid library table: " + why); };
  if (t == nullptr) fail("crvios_entry returned CRVIOS_OK but no table");
  if (t->struct_size < sizeof(crvios_library))
    fail("struct_size " + std::to_string(t->struct_size) + " < " + std::to_string(sizeof(crvios_library)));
  if (t->abi_version != spoken)
    fail("abi_version " + std::to_string(t->abi_version) + " differs from the negotiated " + std::to_string(spoken));
  if (!t->init || !t->deinit || !t->plugin_count || !t->plugin_descriptor || !t->create_estimator ||
      !t->create_policy)
    fail("a required function pointer is NULL");
}

}  // namespace

std::string kind_name(uint32_t kind) {
  if (kind == CRVIOS_KIND_ESTIMATOR) return "estimator";
  if (kind == CRVIOS_KIND_POLICY) return "policy";
  return "unknown(" + std::to_string(kind) + ")";
}

void set_plugin_log_sink(PluginLogSink s) {
  std::lock_guard<std::mutex> lock(sink_mutex());
  sink() = std::move(s);
}

Negotiation negotiate(crvios_entry_fn entry, uint32_t offer_min, uint32_t offer_max) {
  Negotiation n;
  n.status = entry(offer_min, offer_max, &n.abi_spoken, &n.library);
  return n;
}

PluginLibrary::PluginLibrary(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

PluginLibrary::~PluginLibrary() {
  if (impl_ && impl_->initialized) impl_->table->deinit();
  // impl_->library unloads the file when impl_ is destroyed, after deinit.
}

std::shared_ptr<PluginLibrary> PluginLibrary::open(const std::string& path_in) {
  const std::string path = canonical_path(path_in);
  LoadedTable& t = loaded();
  std::unique_lock<std::mutex> lock(t.mutex);
  for (;;) {
    auto it = t.by_path.find(path);
    if (it == t.by_path.end()) break;
    if (auto alive = it->second.lock()) return alive;
    // The last owner is unloading it right now: wait, so that init and
    // deinit of one file never overlap.
    t.closed.wait(lock);
  }

  auto impl = std::make_unique<Impl>();
  impl->path = path;
  if (!std::filesystem::is_regular_file(path)) throw PluginError(path + ": no such plugin file");
  try {
    impl->library.load(boost::dll::fs::path(path),
                       boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    throw PluginError(path + ": cannot load: " + dl_reason(e));
  }
  // Never unmapped once loaded (RTLD_NODELETE, set on the loaded image by a
  // second, no-load open): a plugin's dependencies may keep global state
  // that outlives dlclose (Ceres' glog and gflags registries, atexit
  // handlers, thread-locals), which would dangle or crash at exit once the
  // code is gone. The plugin's own init/deinit still run on every load and
  // unload; only the image stays. Discovery opens every library on the
  // search path, so this applies to plugins that are never used, too.
  if (void* pin = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_NOLOAD | RTLD_NODELETE)) ::dlclose(pin);
  if (!impl->library.has(CRVIOS_ENTRY_SYMBOL))
    throw PluginError(path + ": not a crvios plugin: symbol " CRVIOS_ENTRY_SYMBOL " not found");
  impl->entry = &impl->library.get<int32_t(uint32_t, uint32_t, uint32_t*, const crvios_library**)>(CRVIOS_ENTRY_SYMBOL);

  const Negotiation n = negotiate(impl->entry, kHostAbiMin, kHostAbiMax);
  if (n.status != CRVIOS_OK || n.abi_spoken < kHostAbiMin || n.abi_spoken > kHostAbiMax) {
    throw PluginError(path + ": plugin speaks ABI " + std::to_string(n.abi_spoken) + ", host speaks " +
                      std::to_string(kHostAbiMin) + ".." + std::to_string(kHostAbiMax) + " (crvios_entry returned " +
                      status_name(n.status) + ")");
  }
  check_table(path, n.library, n.abi_spoken);
  impl->table = n.library;

  impl->host.struct_size = sizeof(crvios_host);
  impl->host.abi_version = n.abi_spoken;
  impl->host.name = "crvios";
  impl->host.version = CRVIOS_VERSION;
  impl->host.host_data = impl.get();
  impl->host.log = &host_log;
  impl->host.get_extension = &host_extension;
  const int32_t init_status = impl->table->init(&impl->host);
  if (init_status < 0) throw PluginError(path + ": init failed with " + status_name(init_status));
  impl->initialized = true;

  std::shared_ptr<PluginLibrary> lib(new PluginLibrary(std::move(impl)), [](PluginLibrary* p) {
    LoadedTable& table = loaded();
    std::lock_guard<std::mutex> guard(table.mutex);
    table.by_path.erase(p->path());
    delete p;
    table.closed.notify_all();
  });
  t.by_path[path] = lib;
  return lib;
}

const std::string& PluginLibrary::path() const { return impl_->path; }
uint32_t PluginLibrary::abi_version() const { return impl_->table->abi_version; }
const crvios_library& PluginLibrary::table() const { return *impl_->table; }
crvios_entry_fn PluginLibrary::entry() const { return impl_->entry; }

std::vector<PluginDescriptor> PluginLibrary::descriptors() const {
  std::vector<PluginDescriptor> out;
  const uint32_t count = impl_->table->plugin_count();
  const auto str = [](const char* s) { return s ? std::string(s) : std::string(); };
  for (uint32_t i = 0; i < count; ++i) {
    const crvios_plugin_descriptor* d = impl_->table->plugin_descriptor(i);
    if (d == nullptr) continue;
    PluginDescriptor p;
    p.kind = d->kind;
    p.id = str(d->id);
    p.name = str(d->name);
    p.version = str(d->version);
    p.vendor = str(d->vendor);
    p.description = str(d->description);
    out.push_back(std::move(p));
  }
  return out;
}

bool PluginLibrary::has_plugin(const std::string& id, uint32_t kind) const {
  for (const PluginDescriptor& d : descriptors())
    if (d.id == id && d.kind == kind) return true;
  return false;
}

namespace {

template <class V>
bool vtable_complete(const V* v) {
  if (v->struct_size < sizeof(V) || !v->destroy || !v->param_count || !v->param_info || !v->param_get ||
      !v->param_set || !v->start || !v->add_imu || !v->last_error)
    return false;
  return true;
}

}  // namespace

EstimatorInstance PluginLibrary::create_estimator(const std::string& id, const std::string& config_json,
                                                  const crvios_calibration& calibration) const {
  crvios_estimator_config config{};
  config.struct_size = sizeof config;
  config.config_json = config_json.c_str();
  config.calibration = &calibration;
  char error[1024] = {0};
  const crvios_estimator* raw = impl_->table->create_estimator(id.c_str(), &config, error, sizeof error);
  error[sizeof error - 1] = '\0';
  if (raw == nullptr)
    throw PluginError("estimator '" + id + "' (" + impl_->path + ") refused to be created: " +
                      (error[0] ? std::string(error) : std::string("no reason given")));
  if (!vtable_complete(raw) || !raw->add_frame || !raw->get_state || !raw->get_frame_stats) {
    if (raw->struct_size >= sizeof(uint32_t) * 2 + sizeof(void*) * 2 && raw->destroy) raw->destroy(raw);
    throw PluginError("estimator '" + id + "' (" + impl_->path + "): malformed vtable (short or NULL functions)");
  }
  return EstimatorInstance(shared_from_this(), raw, id);
}

PolicyInstance PluginLibrary::create_policy(const std::string& id, const std::string& config_json) const {
  crvios_policy_config config{};
  config.struct_size = sizeof config;
  config.config_json = config_json.c_str();
  char error[1024] = {0};
  const crvios_policy* raw = impl_->table->create_policy(id.c_str(), &config, error, sizeof error);
  error[sizeof error - 1] = '\0';
  if (raw == nullptr)
    throw PluginError("policy '" + id + "' (" + impl_->path + ") refused to be created: " +
                      (error[0] ? std::string(error) : std::string("no reason given")));
  if (!vtable_complete(raw) || !raw->add_resource || !raw->decide || !raw->frame_done) {
    if (raw->struct_size >= sizeof(uint32_t) * 2 + sizeof(void*) * 2 && raw->destroy) raw->destroy(raw);
    throw PluginError("policy '" + id + "' (" + impl_->path + "): malformed vtable (short or NULL functions)");
  }
  return PolicyInstance(shared_from_this(), raw, id);
}

size_t PluginLibrary::loaded_count() {
  LoadedTable& t = loaded();
  std::lock_guard<std::mutex> lock(t.mutex);
  size_t n = 0;
  for (const auto& [path, weak] : t.by_path)
    if (!weak.expired()) ++n;
  return n;
}

bool PluginLibrary::is_loaded(const std::string& path) {
  LoadedTable& t = loaded();
  std::lock_guard<std::mutex> lock(t.mutex);
  const auto it = t.by_path.find(canonical_path(path));
  return it != t.by_path.end() && !it->second.expired();
}

}  // namespace crvios::plugin_host
