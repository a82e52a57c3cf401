/*
 * crvios plugin ABI -- the library entry point, version negotiation and the
 * plugin factory.
 *
 * A plugin library exports exactly one symbol, CRVIOS_ENTRY_SYMBOL
 * ("crvios_entry"), a function of type crvios_entry_fn:
 *
 *   int32_t crvios_entry(uint32_t host_abi_min, uint32_t host_abi_max,
 *                        uint32_t* abi_spoken, const crvios_library** library);
 *
 * The host offers the closed range of ABI versions it speaks. The plugin
 * writes to *abi_spoken the version it chooses inside that range and sets
 * *library to its library table, returning CRVIOS_OK; or, when it speaks no
 * version in the range, writes the highest version it does speak to
 * *abi_spoken, sets *library to NULL and returns CRVIOS_ERR_UNSUPPORTED.
 * The signature of crvios_entry is frozen for all ABI versions.
 * Thread: any, but not concurrently with init/deinit.
 *
 * Everything else is reached through the crvios_library table, whose layout
 * belongs to the negotiated ABI version.
 */
#ifndef CRVIOS_ENTRY_H
#define CRVIOS_ENTRY_H

#include <stdint.h>

#include "estimator.h"
#include "policy.h"
#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Log levels for crvios_host.log. */
#define CRVIOS_LOG_DEBUG 0u
#define CRVIOS_LOG_INFO 1u
#define CRVIOS_LOG_WARNING 2u
#define CRVIOS_LOG_ERROR 3u

/* What the host offers a library. Valid from init until deinit returns. */
typedef struct crvios_host {
  uint32_t struct_size;
  uint32_t abi_version; /* the negotiated version */
  const char* name;     /* "crvios" */
  const char* version;  /* host version string */
  void* host_data;      /* the host's; plugins pass it back untouched */
  /* Writes a message to the host's log. Thread-safe, any thread. */
  void (*log)(const struct crvios_host* host, uint32_t level, const char* message);
  /* Host extension by versioned id; NULL if absent. Any thread. */
  const void* (*get_extension)(const struct crvios_host* host, const char* extension_id);
} crvios_host;

/* Describes one plugin of a library. Static: valid while the library is
 * loaded. */
typedef struct crvios_plugin_descriptor {
  uint32_t struct_size;
  uint32_t kind;           /* CRVIOS_KIND_ESTIMATOR / CRVIOS_KIND_POLICY */
  const char* id;          /* unique, [a-z0-9_.-]+, e.g. "msckf" */
  const char* name;        /* human readable */
  const char* version;     /* the plugin's own version, e.g. "1.2.0" */
  const char* vendor;
  const char* description; /* one paragraph; honest about what it is */
} crvios_plugin_descriptor;

typedef struct crvios_library {
  uint32_t struct_size;
  uint32_t abi_version; /* equals *abi_spoken of the entry call */

  /* Called once by the host before anything else of the library, main
   * thread. Returns CRVIOS_OK or an error (the host then unloads). init and
   * deinit are reference counted by the host: init is called once per load. */
  int32_t (*init)(const crvios_host* host);
  /* Called once after the last instance is destroyed, main thread. */
  void (*deinit)(void);

  /* Plugins in the library. Any thread after init. descriptor returns NULL
   * for index >= plugin_count. */
  uint32_t (*plugin_count)(void);
  const crvios_plugin_descriptor* (*plugin_descriptor)(uint32_t index);

  /* Creates an estimator by exact id. Returns NULL (and writes a
   * NUL-terminated reason into error, truncated to error_size, when error is
   * not NULL) if the id is unknown, is not an estimator, or the config is
   * invalid. Any thread after init. */
  const crvios_estimator* (*create_estimator)(const char* id, const crvios_estimator_config* config,
                                              char* error, uint32_t error_size);
  /* Creates a policy; same contract. */
  const crvios_policy* (*create_policy)(const char* id, const crvios_policy_config* config, char* error,
                                        uint32_t error_size);

  /* Library extension by versioned id; NULL if absent. */
  const void* (*get_extension)(const char* extension_id);
} crvios_library;

typedef int32_t (*crvios_entry_fn)(uint32_t host_abi_min, uint32_t host_abi_max, uint32_t* abi_spoken,
                                   const crvios_library** library);

#ifdef __cplusplus
}
#endif

#endif /* CRVIOS_ENTRY_H */
