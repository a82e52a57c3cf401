/* crvios_diverging: estimator "diverging" for the host's divergence
 * detection. It ignores its input and reports a vehicle moving along x at
 * 1 m/s from its first frame, with a small pose covariance, until the
 * fault_frame-th frame it processes (0-based, counted per instance, so that
 * a fresh instance after a reset faults again fault_frame frames later).
 * From that frame on its state has the fault named by "fault":
 *   "nan"        p_w_i.x is NaN
 *   "jump"       p_w_i is 1 km further along x (the offset stays)
 *   "speed"      v_w_i.x is 500 m/s (the position still moves at 1 m/s)
 *   "covariance" the position variances are 1e8 m^2 (sigma 10 km)
 * Config: {"fault_frame": N, "fault": "..."}; without fault_frame it never
 * faults. Built outside the plugin directory, as the other faulty fixtures.
 *
 * The same library has two estimators for estimator isolation (the host's
 * worker process): "crash_on_frame" raises SIGSEGV and "hang_on_frame"
 * sleeps forever in add_frame of their fault_frame-th frame (config
 * {"fault_frame": N}, required), with the same state as "diverging" until then. */
#define _POSIX_C_SOURCE 200809L

#include <crvios/crvios.h>

#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fixture_entry.h"

/* FAULT_REINIT is no fault: the estimator re-initializes on the fault frame
 * (no state) and goes on 1 km away, in a world frame of its own. */
enum fault { FAULT_NONE, FAULT_NAN, FAULT_JUMP, FAULT_SPEED, FAULT_COVARIANCE, FAULT_REINIT, FAULT_CRASH, FAULT_HANG };

typedef struct diverging {
  crvios_estimator vtable;
  long fault_frame; /* -1: never */
  enum fault fault;
  int started;
  long frames;
  int64_t first_t_ns, last_t_ns;
  char error[128];
} diverging;

static diverging* self_of(const crvios_estimator* e) { return (diverging*)e->plugin_data; }

static void set_error(diverging* d, const char* text) {
  strncpy(d->error, text, sizeof d->error - 1);
  d->error[sizeof d->error - 1] = '\0';
}

/* The value after "key": in a flat JSON object; NULL when absent. Enough for
 * the two keys of this fixture's config, not a JSON parser. */
static const char* json_value(const char* json, const char* key) {
  const char* at = strstr(json, key);
  if (at == NULL) return NULL;
  at = strchr(at + strlen(key), ':');
  if (at == NULL) return NULL;
  ++at;
  while (*at == ' ') ++at;
  return at;
}

static int parse_config(diverging* d, const char* json) {
  const char* frame = json_value(json, "\"fault_frame\"");
  const char* fault = json_value(json, "\"fault\"");
  d->fault_frame = frame != NULL ? strtol(frame, NULL, 10) : -1;
  d->fault = FAULT_NONE;
  if (fault == NULL) return d->fault_frame < 0;
  if (strncmp(fault, "\"nan\"", 5) == 0) d->fault = FAULT_NAN;
  else if (strncmp(fault, "\"jump\"", 6) == 0) d->fault = FAULT_JUMP;
  else if (strncmp(fault, "\"speed\"", 7) == 0) d->fault = FAULT_SPEED;
  else if (strncmp(fault, "\"covariance\"", 12) == 0) d->fault = FAULT_COVARIANCE;
  else if (strncmp(fault, "\"reinit\"", 8) == 0) d->fault = FAULT_REINIT;
  return d->fault != FAULT_NONE;
}

static void destroy(const crvios_estimator* e) { free(self_of(e)); }
static uint32_t param_count(const crvios_estimator* e) {
  (void)e;
  return 0;
}
static int32_t param_info(const crvios_estimator* e, uint32_t index, crvios_param_info* out) {
  (void)e;
  (void)index;
  (void)out;
  return CRVIOS_ERR_OUT_OF_RANGE;
}
static int32_t param_get(const crvios_estimator* e, const char* id, double* value) {
  (void)id;
  (void)value;
  set_error(self_of(e), "diverging has no parameters");
  return CRVIOS_ERR_UNKNOWN_ID;
}
static int32_t param_set(const crvios_estimator* e, const char* id, double value) {
  (void)value;
  return param_get(e, id, NULL);
}
static int32_t start(const crvios_estimator* e) {
  diverging* d = self_of(e);
  if (d->started) {
    set_error(d, "started twice");
    return CRVIOS_ERR_BAD_STATE;
  }
  d->started = 1;
  return CRVIOS_OK;
}
static int32_t add_imu(const crvios_estimator* e, const crvios_imu_sample* s) {
  (void)s;
  return self_of(e)->started ? CRVIOS_OK : CRVIOS_ERR_BAD_STATE;
}
static int32_t add_frame(const crvios_estimator* e, const crvios_frame* f) {
  diverging* d = self_of(e);
  if (!d->started) return CRVIOS_ERR_BAD_STATE;
  if (d->frames == d->fault_frame && d->fault == FAULT_CRASH) raise(SIGSEGV);
  while (d->frames == d->fault_frame && d->fault == FAULT_HANG) sleep(1);
  if (d->frames == 0) d->first_t_ns = f->t_ns;
  d->last_t_ns = f->t_ns;
  ++d->frames;
  return CRVIOS_OK;
}
static int32_t get_state(const crvios_estimator* e, crvios_state* out) {
  const diverging* d = self_of(e);
  const int faulted = d->fault_frame >= 0 && d->frames > d->fault_frame;
  int i;
  if (d->frames == 0 || (d->fault == FAULT_REINIT && d->frames == d->fault_frame + 1)) {
    out->flags = 0;
    out->status = CRVIOS_TRACKING_INITIALIZING;
    return CRVIOS_NOT_READY;
  }
  out->flags = CRVIOS_STATE_POSE_VALID | CRVIOS_STATE_VELOCITY_VALID | CRVIOS_STATE_COVARIANCE_VALID;
  out->status = CRVIOS_TRACKING_OK;
  out->t_ns = d->last_t_ns;
  out->p_w_i[0] = (double)(d->last_t_ns - d->first_t_ns) * 1e-9;
  out->p_w_i[1] = out->p_w_i[2] = 0;
  out->q_w_i[0] = out->q_w_i[1] = out->q_w_i[2] = 0;
  out->q_w_i[3] = 1;
  out->v_w_i[0] = 1;
  out->v_w_i[1] = out->v_w_i[2] = 0;
  for (i = 0; i < 36; ++i) out->covariance_pose[i] = i % 7 == 0 ? 1e-4 : 0;
  if (faulted) {
    if (d->fault == FAULT_NAN) out->p_w_i[0] = NAN;
    if (d->fault == FAULT_JUMP || d->fault == FAULT_REINIT) out->p_w_i[0] += 1000.0;
    if (d->fault == FAULT_SPEED) out->v_w_i[0] = 500.0;
    if (d->fault == FAULT_COVARIANCE)
      for (i = 3; i < 6; ++i) out->covariance_pose[i * 7] = 1e8;
  }
  return CRVIOS_OK;
}
static int32_t get_frame_stats(const crvios_estimator* e, crvios_frame_stats* out) {
  (void)e;
  (void)out;
  return CRVIOS_NOT_READY;
}
static uint32_t last_error(const crvios_estimator* e, char* buffer, uint32_t size) {
  const diverging* d = self_of(e);
  const size_t n = strlen(d->error);
  if (buffer != NULL && size > 0) {
    const size_t copy = n < size - 1 ? n : size - 1;
    memcpy(buffer, d->error, copy);
    buffer[copy] = '\0';
  }
  return (uint32_t)n;
}
static const void* get_extension(const crvios_estimator* e, const char* id) {
  (void)e;
  (void)id;
  return NULL;
}

static const crvios_estimator* create_estimator(const char* id, const crvios_estimator_config* config, char* error,
                                                uint32_t error_size) {
  diverging* d;
  enum fault implied = FAULT_NONE;
  if (id == NULL || config == NULL || config->config_json == NULL) return NULL;
  if (strcmp(id, "crash_on_frame") == 0) implied = FAULT_CRASH;
  else if (strcmp(id, "hang_on_frame") == 0) implied = FAULT_HANG;
  else if (strcmp(id, "diverging") != 0) return NULL;
  d = (diverging*)calloc(1, sizeof *d);
  if (d == NULL) return NULL;
  if (implied != FAULT_NONE) {
    (void)parse_config(d, config->config_json);
    d->fault = implied;
  }
  if (implied != FAULT_NONE ? d->fault_frame < 0 : !parse_config(d, config->config_json)) {
    if (error != NULL && error_size > 0) {
      strncpy(error,
              implied != FAULT_NONE ? "expected {\"fault_frame\": N}"
                                    : "expected {\"fault_frame\": N, \"fault\": \"nan|jump|speed|covariance\"}",
              error_size - 1);
      error[error_size - 1] = '\0';
    }
    free(d);
    return NULL;
  }
  d->vtable.struct_size = sizeof d->vtable;
  d->vtable.plugin_data = d;
  d->vtable.destroy = destroy;
  d->vtable.param_count = param_count;
  d->vtable.param_info = param_info;
  d->vtable.param_get = param_get;
  d->vtable.param_set = param_set;
  d->vtable.start = start;
  d->vtable.add_imu = add_imu;
  d->vtable.add_frame = add_frame;
  d->vtable.get_state = get_state;
  d->vtable.get_frame_stats = get_frame_stats;
  d->vtable.last_error = last_error;
  d->vtable.get_extension = get_extension;
  return &d->vtable;
}

static const crvios_plugin_descriptor k_descriptors[] = {
    {sizeof(crvios_plugin_descriptor), CRVIOS_KIND_ESTIMATOR, "diverging", "Diverging (test fixture)", "1.0.0",
     "crvios", "Moves at 1 m/s along x, then reports a NaN pose, a 1 km jump, 500 m/s or a blown-up covariance."},
    {sizeof(crvios_plugin_descriptor), CRVIOS_KIND_ESTIMATOR, "crash_on_frame", "Crash on frame N (test fixture)",
     "1.0.0", "crvios", "Moves at 1 m/s along x; raises SIGSEGV in add_frame of its fault_frame-th frame."},
    {sizeof(crvios_plugin_descriptor), CRVIOS_KIND_ESTIMATOR, "hang_on_frame", "Hang on frame N (test fixture)",
     "1.0.0", "crvios", "Moves at 1 m/s along x; never returns from add_frame of its fault_frame-th frame."}};

static int32_t lib_init(const crvios_host* host) {
  (void)host;
  return CRVIOS_OK;
}
static void lib_deinit(void) {}
static uint32_t lib_plugin_count(void) { return 3; }
static const crvios_plugin_descriptor* lib_plugin_descriptor(uint32_t index) {
  return index < 3 ? &k_descriptors[index] : NULL;
}
/* No policies and no library extensions: both lookups find nothing. */
static const crvios_policy* lib_create_policy(const char* id, const crvios_policy_config* config, char* error,
                                              uint32_t error_size) {
  (void)id, (void)config, (void)error, (void)error_size;
  return NULL;
}
static const void* lib_get_extension(const char* id) { return (void)id, NULL; }

static const crvios_library k_library = {sizeof(crvios_library), CRVIOS_ABI_VERSION, lib_init,          lib_deinit,
                                         lib_plugin_count,       lib_plugin_descriptor, create_estimator, lib_create_policy,
                                         lib_get_extension};

CRVIOS_EXPORT int32_t crvios_entry(uint32_t host_abi_min, uint32_t host_abi_max, uint32_t* abi_spoken,
                                   const crvios_library** library) {
  return fixture_negotiate(host_abi_min, host_abi_max, abi_spoken, library, &k_library);
}
