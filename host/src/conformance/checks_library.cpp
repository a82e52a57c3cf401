// Library-level checks and creation refusals.
#include <dlfcn.h>

#include <cctype>
#include <cstring>
#include <set>

#include "common.hpp"

namespace crvios::conformance {

using plugin_host::kind_name;
using plugin_host::status_name;

Verdict check_library_load(const PluginRef& ref, const Options&) {
  std::shared_ptr<plugin_host::PluginLibrary> lib;
  try {
    lib = load_library(ref.path);
  } catch (const std::exception& e) {
    return {Outcome::Fail, e.what(), nullptr};
  }
  nlohmann::json plugins = nlohmann::json::array();
  for (const auto& d : lib->descriptors()) plugins.push_back({{"id", d.id}, {"kind", d.kind}});
  Verdict v{Outcome::Pass,
            "loaded (RTLD_NOW|RTLD_LOCAL), ABI " + std::to_string(lib->abi_version()) + ", " +
                std::to_string(plugins.size()) + " plugin(s)",
            {{"plugins", plugins}}};
  return v;
}

Verdict check_library_negotiation(const PluginRef& ref, const Options&) {
  auto lib = load_library(ref.path);
  Findings f;
  const uint32_t offers[][2] = {{99, 99}, {0, 0}, {CRVIOS_ABI_VERSION + 1, CRVIOS_ABI_VERSION + 10}};
  for (const auto& offer : offers) {
    const std::string what =
        "crvios_entry offered [" + std::to_string(offer[0]) + "," + std::to_string(offer[1]) + "]";
    uint32_t spoken = 0xFFFFFFFFu;
    const crvios_library* table = reinterpret_cast<const crvios_library*>(&spoken);  // sentinel, must be reset
    const int32_t status = lib->entry()(offer[0], offer[1], &spoken, &table);
    if (status >= 0) {
      f.fail(what + " accepted (" + status_name(status) + ", abi_spoken " + std::to_string(spoken) +
             "): a version the host does not speak must be refused");
      continue;
    }
    if (status != CRVIOS_ERR_UNSUPPORTED)
      f.warn(what + " refused with " + status_name(status) + " instead of CRVIOS_ERR_UNSUPPORTED");
    if (table != nullptr) f.fail(what + ": refused but *library not set to NULL");
    if (spoken == 0xFFFFFFFFu)
      f.fail(what + ": refused without setting *abi_spoken to the version the plugin speaks");
    else if (spoken >= offer[0] && spoken <= offer[1])
      f.fail(what + ": refused, yet abi_spoken " + std::to_string(spoken) + " lies inside the offer");
  }
  // The offer the host really makes must still work after refusals.
  const plugin_host::Negotiation again = plugin_host::negotiate(lib->entry(), plugin_host::kHostAbiMin, plugin_host::kHostAbiMax);
  if (again.status != CRVIOS_OK || again.library == nullptr)
    f.fail("the host's own offer failed after the refusals: " + status_name(again.status));
  return f.verdict("unsupported offers [99,99], [0,0], [" + std::to_string(CRVIOS_ABI_VERSION + 1) + "," +
                   std::to_string(CRVIOS_ABI_VERSION + 10) + "] refused with abi_spoken set");
}

Verdict check_library_descriptors(const PluginRef& ref, const Options&) {
  auto lib = load_library(ref.path);
  const crvios_library& t = lib->table();
  Findings f;
  const uint32_t count = t.plugin_count();
  if (count == 0) f.fail("plugin_count is 0: a library without plugins");
  std::set<std::string> ids;
  for (uint32_t i = 0; i < count; ++i) {
    const crvios_plugin_descriptor* d = t.plugin_descriptor(i);
    const std::string at = "descriptor " + std::to_string(i);
    if (d == nullptr) {
      f.fail(at + " is NULL although index < plugin_count");
      continue;
    }
    if (d->struct_size < sizeof(crvios_plugin_descriptor))
      f.fail(at + ": struct_size " + std::to_string(d->struct_size) + " < " +
             std::to_string(sizeof(crvios_plugin_descriptor)));
    const auto text = [&](const char* s, const char* field, bool required) {
      if (s == nullptr) {
        f.fail(at + ": " + field + " is NULL");
        return std::string();
      }
      const std::string v(s, strnlen(s, 4096));
      if (v.empty() && required) f.fail(at + ": empty " + field);
      return v;
    };
    const std::string id = text(d->id, "id", true);
    const std::string label = id.empty() ? at : "'" + id + "'";
    if (!id.empty() && !id_charset_ok(id)) f.fail(label + ": id must match [a-z0-9_.-]+");
    if (id.size() >= CRVIOS_ID_SIZE) f.fail(label + ": id longer than CRVIOS_ID_SIZE-1");
    if (!id.empty() && !ids.insert(id).second) f.fail(label + ": id used by two plugins of the library");
    const std::string name = text(d->name, "name", true);
    const std::string version = text(d->version, "version", true);
    (void)name;
    (void)version;
    text(d->vendor, "vendor", false);
    if (text(d->description, "description", false).empty()) f.warn(label + ": empty description");
    if (d->kind != CRVIOS_KIND_ESTIMATOR && d->kind != CRVIOS_KIND_POLICY)
      f.fail(label + ": unknown kind " + std::to_string(d->kind));
  }
  if (t.plugin_descriptor(count) != nullptr) f.warn("plugin_descriptor(plugin_count) is not NULL");
  return f.verdict(std::to_string(count) + " descriptor(s) sane");
}

Verdict check_library_cycles(const PluginRef& ref, const Options& options) {
  Findings f;
  bool stays_mapped = false;
  for (int c = 0; c < options.cycles && !f.failed(); ++c) {
    {
      auto lib = load_library(ref.path);
      for (const auto& d : lib->descriptors()) {
        try {
          if (d.kind == CRVIOS_KIND_ESTIMATOR) {
            auto e = make_estimator(*lib, d.id);
            e.params();
          } else if (d.kind == CRVIOS_KIND_POLICY) {
            auto p = make_policy(*lib, d.id);
            p.params();
          }
        } catch (const std::exception& e) {
          f.fail("cycle " + std::to_string(c) + ": " + e.what());
        }
      }
    }
    if (plugin_host::PluginLibrary::is_loaded(ref.path)) f.fail("library still held after its last reference died");
    if (void* h = ::dlopen(ref.path.c_str(), RTLD_NOW | RTLD_NOLOAD)) {
      stays_mapped = true;
      ::dlclose(h);
    }
  }
  std::string msg = std::to_string(options.cycles) + " cycles of load/init/create/destroy/deinit/unload";
  if (stays_mapped) msg += " (the file stays mapped after dlclose: it is marked NODELETE, e.g. by STB_GNU_UNIQUE symbols)";
  return f.verdict(msg);
}

namespace {

template <class Create>
void expect_refused(Findings& f, const std::string& what, Create&& create) {
  char error[512];
  std::memset(error, 0x7f, sizeof error);  // no NUL: shows a missing terminator
  const bool created = create(error, static_cast<uint32_t>(sizeof error));
  if (created) {
    f.fail(what + " created an instance");
    return;
  }
  if (strnlen(error, sizeof error) == sizeof error)
    f.warn(what + " refused without writing a NUL-terminated reason");
  else if (error[0] == '\0')
    f.warn(what + " refused with an empty reason");
}

}  // namespace

Verdict check_create_refusals(const PluginRef& ref, const Options&) {
  auto lib = load_library(ref.path);
  const crvios_library& t = lib->table();
  std::set<std::string> same_kind;
  for (const auto& d : lib->descriptors())
    if (d.kind == ref.kind) same_kind.insert(d.id);
  std::string upper = ref.id;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  std::vector<std::string> bad = {"", "no_such_plugin_conformance", ref.id + "X", ref.id + " ", " " + ref.id, upper,
                                  ref.id.substr(0, ref.id.size() - 1)};
  Findings f;
  crvios_estimator_config ec{sizeof(crvios_estimator_config), 0, "{}", &suite_calibration()};
  crvios_policy_config pc{sizeof(crvios_policy_config), 0, "{}"};
  const auto try_estimator = [&](const std::string& id, const std::string& what) {
    expect_refused(f, what, [&](char* e, uint32_t n) {
      const crvios_estimator* x = t.create_estimator(id.c_str(), &ec, e, n);
      if (x) x->destroy(x);
      return x != nullptr;
    });
  };
  const auto try_policy = [&](const std::string& id, const std::string& what) {
    expect_refused(f, what, [&](char* e, uint32_t n) {
      const crvios_policy* x = t.create_policy(id.c_str(), &pc, e, n);
      if (x) x->destroy(x);
      return x != nullptr;
    });
  };
  size_t tried = 0;
  for (const std::string& id : bad) {
    if (same_kind.count(id)) continue;
    const std::string what = "create with id \"" + id + "\"";
    if (ref.kind == CRVIOS_KIND_ESTIMATOR) try_estimator(id, what);
    else try_policy(id, what);
    ++tried;
  }
  // The right id through the other kind's factory.
  if (ref.kind == CRVIOS_KIND_ESTIMATOR) try_policy(ref.id, "create_policy with estimator id \"" + ref.id + "\"");
  else try_estimator(ref.id, "create_estimator with policy id \"" + ref.id + "\"");
  return f.verdict(std::to_string(tried + 1) + " wrong ids refused (" + kind_name(ref.kind) + ")");
}

Verdict check_create_null_id(const PluginRef& ref, const Options&) {
  auto lib = load_library(ref.path);
  const crvios_library& t = lib->table();
  Findings f;
  char error[256] = {0};
  if (ref.kind == CRVIOS_KIND_ESTIMATOR) {
    crvios_estimator_config ec{sizeof(crvios_estimator_config), 0, "{}", &suite_calibration()};
    const crvios_estimator* x = t.create_estimator(nullptr, &ec, error, sizeof error);
    if (x) {
      x->destroy(x);
      f.fail("create_estimator(NULL id) created an instance");
    }
    x = t.create_estimator(ref.id.c_str(), nullptr, error, sizeof error);
    if (x) {
      x->destroy(x);
      f.fail("create_estimator(id, NULL config) created an instance");
    }
  } else {
    const crvios_policy* x = t.create_policy(nullptr, nullptr, error, sizeof error);
    if (x) {
      x->destroy(x);
      f.fail("create_policy(NULL id) created an instance");
    }
    x = t.create_policy(ref.id.c_str(), nullptr, error, sizeof error);
    if (x) {
      x->destroy(x);
      f.fail("create_policy(id, NULL config) created an instance");
    }
  }
  return f.verdict("NULL id and NULL config refused");
}

}  // namespace crvios::conformance
