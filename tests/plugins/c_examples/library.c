/* The crvios_c_examples library: entry point, version negotiation and the
 * factory of its two plugins. The only exported symbol is crvios_entry. */
#include <ctype.h>
#include <string.h>

#include "c_examples.h"

static const crvios_plugin_descriptor k_plugins[] = {
    {sizeof(crvios_plugin_descriptor), CRVIOS_KIND_ESTIMATOR, "imu_dead_reckoning", "IMU dead reckoning (C example)",
     "1.0.0", "crvios",
     "IMU-only strapdown integrator written in plain C to exercise the estimator ABI. Not a visual-inertial "
     "estimator: images are validated and ignored, so the pose drifts without bound. Initializes attitude "
     "(roll, pitch) and gyro bias from the first samples at rest; yaw starts at 0."},
    {sizeof(crvios_plugin_descriptor), CRVIOS_KIND_POLICY, "fixed_decimation", "Fixed decimation (C example)", "1.0.0",
     "crvios",
     "Policy written in plain C to exercise the policy ABI: drops every N-th frame (decimation.every_n, online). "
     "Changes no estimator parameter and does not look at resources."},
};
#define PLUGIN_COUNT (sizeof k_plugins / sizeof k_plugins[0])

static const crvios_host* g_host = NULL;

int c_examples_config_is_empty(const char* json) {
  const char* s = json;
  while (isspace((unsigned char)*s)) ++s;
  if (*s++ != '{') return 0;
  while (isspace((unsigned char)*s)) ++s;
  if (*s++ != '}') return 0;
  while (isspace((unsigned char)*s)) ++s;
  return *s == '\0';
}

static void write_error(char* error, uint32_t size, const char* what) {
  size_t n;
  if (error == NULL || size == 0) return;
  n = strlen(what);
  if (n > size - 1) n = size - 1;
  memcpy(error, what, n);
  error[n] = '\0';
}

static int32_t lib_init(const crvios_host* host) {
  g_host = host;
  if (host != NULL && host->log != NULL) host->log(host, CRVIOS_LOG_DEBUG, "crvios_c_examples initialized");
  return CRVIOS_OK;
}
static void lib_deinit(void) { g_host = NULL; }
static uint32_t lib_plugin_count(void) { return (uint32_t)PLUGIN_COUNT; }
static const crvios_plugin_descriptor* lib_plugin_descriptor(uint32_t index) {
  return index < PLUGIN_COUNT ? &k_plugins[index] : NULL;
}

static const crvios_estimator* lib_create_estimator(const char* id, const crvios_estimator_config* config,
                                                    char* error, uint32_t error_size) {
  if (id != NULL && strcmp(id, "imu_dead_reckoning") == 0)
    return c_examples_create_dead_reckoning(config, error, error_size);
  write_error(error, error_size, "no estimator with this id in crvios_c_examples");
  return NULL;
}
static const crvios_policy* lib_create_policy(const char* id, const crvios_policy_config* config, char* error,
                                              uint32_t error_size) {
  if (id != NULL && strcmp(id, "fixed_decimation") == 0)
    return c_examples_create_fixed_decimation(config, error, error_size);
  write_error(error, error_size, "no policy with this id in crvios_c_examples");
  return NULL;
}
static const void* lib_get_extension(const char* id) {
  (void)id;
  return NULL;
}

static const crvios_library k_library = {sizeof(crvios_library), CRVIOS_ABI_VERSION, lib_init, lib_deinit,
                                         lib_plugin_count, lib_plugin_descriptor, lib_create_estimator,
                                         lib_create_policy, lib_get_extension};

CRVIOS_EXPORT int32_t crvios_entry(uint32_t host_abi_min, uint32_t host_abi_max, uint32_t* abi_spoken,
                                   const crvios_library** library) {
  if (abi_spoken == NULL || library == NULL) return CRVIOS_ERR_INVALID_ARGUMENT;
  *abi_spoken = CRVIOS_ABI_VERSION;
  if (host_abi_min > CRVIOS_ABI_VERSION || host_abi_max < CRVIOS_ABI_VERSION) {
    *library = NULL;
    return CRVIOS_ERR_UNSUPPORTED;
  }
  *library = &k_library;
  return CRVIOS_OK;
}
