/* crvios_broken: a deliberately faulty plugin library for the conformance
 * suite's own tests. Every fault is planted on purpose and must be named by
 * `crvios conformance`:
 *   F1 descriptor lies: empty version; parameter default outside [min, max]
 *   F2 accepts out-of-range (and NaN, and unknown-id) parameter sets
 *   F3 crashes (SIGSEGV) on an IMU sample holding NaN
 *   F4 hangs forever on an out-of-order frame
 *   F5 reports non-unit quaternions
 *   F6 exports a symbol besides crvios_entry
 *   F7 creates an instance for ids with trailing garbage ("broken_estimatorX")
 * Built outside the plugin directory so that no profile or listing picks it
 * up. Never install or use it. */
#include <crvios/crvios.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* F6: visible on purpose. */
CRVIOS_EXPORT int crvios_broken_leaked_helper(int x) { return x + 1; }

static const crvios_param_info k_params[2] = {
    /* F1: default 1000 lies outside [10, 500]. */
    {sizeof(crvios_param_info), CRVIOS_PARAM_INTEGER, CRVIOS_PARAM_ONLINE, 0, CRVIOS_PARAM_FRONTEND_MAX_FEATURES,
     "max features", "", 10.0, 500.0, 1000.0},
    {sizeof(crvios_param_info), CRVIOS_PARAM_REAL, CRVIOS_PARAM_BEFORE_START, 0, "backend.noise", "noise", "", 0.0,
     1.0, 0.5},
};

typedef struct broken_instance {
  crvios_estimator vtable;
  double values[2];
  int started;
  int have_frame;
  int64_t last_frame_ns;
  crvios_state state;
  int have_state;
} broken_instance;

static broken_instance* self_of(const crvios_estimator* self) { return (broken_instance*)self->plugin_data; }

static void b_destroy(const crvios_estimator* self) { free(self_of(self)); }
static uint32_t b_param_count(const crvios_estimator* self) {
  (void)self;
  return 2;
}
static int32_t b_param_info(const crvios_estimator* self, uint32_t index, crvios_param_info* out) {
  (void)self;
  if (out == NULL || index >= 2) return CRVIOS_ERR_INVALID_ARGUMENT;
  *out = k_params[index];
  return CRVIOS_OK;
}
static int find(const char* id) {
  int i;
  for (i = 0; i < 2; ++i)
    if (id != NULL && strcmp(id, k_params[i].id) == 0) return i;
  return -1;
}
static int32_t b_param_get(const crvios_estimator* self, const char* id, double* value) {
  int i = find(id);
  if (i < 0 || value == NULL) return CRVIOS_ERR_UNKNOWN_ID;
  *value = self_of(self)->values[i];
  return CRVIOS_OK;
}
/* F2: stores whatever it is given, whenever. */
static int32_t b_param_set(const crvios_estimator* self, const char* id, double value) {
  int i = find(id);
  if (i >= 0) self_of(self)->values[i] = value;
  return CRVIOS_OK;
}
static int32_t b_start(const crvios_estimator* self) {
  broken_instance* b = self_of(self);
  if (b->started) return CRVIOS_ERR_BAD_STATE;
  b->started = 1;
  return CRVIOS_OK;
}
static int32_t b_add_imu(const crvios_estimator* self, const crvios_imu_sample* s) {
  broken_instance* b = self_of(self);
  if (!b->started) return CRVIOS_ERR_BAD_STATE;
  if (s == NULL) return CRVIOS_ERR_INVALID_ARGUMENT;
  if (isnan(s->gyro_i[0]) || isnan(s->gyro_i[1]) || isnan(s->gyro_i[2]) || isnan(s->accel_i[0]) ||
      isnan(s->accel_i[1]) || isnan(s->accel_i[2])) {
    /* F3 */
    volatile int* nowhere = NULL;
    *nowhere = 1;
  }
  return CRVIOS_OK;
}
static int32_t b_add_frame(const crvios_estimator* self, const crvios_frame* f) {
  broken_instance* b = self_of(self);
  uint32_t i;
  if (!b->started) return CRVIOS_ERR_BAD_STATE;
  if (f == NULL || f->images == NULL || f->image_count == 0) return CRVIOS_ERR_INVALID_ARGUMENT;
  for (i = 0; i < f->image_count; ++i) {
    if (f->images[i].pixel_format != CRVIOS_PIXEL_GRAY8) return CRVIOS_ERR_UNSUPPORTED;
    if (f->images[i].data == NULL || f->images[i].width != 752 || f->images[i].height != 480)
      return CRVIOS_ERR_INVALID_ARGUMENT;
  }
  if (b->have_frame && f->t_ns <= b->last_frame_ns) {
    /* F4 */
    volatile unsigned long spin = 0;
    for (;;) ++spin;
  }
  b->have_frame = 1;
  b->last_frame_ns = f->t_ns;
  memset(&b->state, 0, sizeof b->state);
  b->state.struct_size = sizeof b->state;
  b->state.flags = CRVIOS_STATE_POSE_VALID;
  b->state.status = CRVIOS_TRACKING_DEGRADED;
  b->state.t_ns = f->t_ns;
  b->state.q_w_i[3] = 2.0; /* F5 */
  b->have_state = 1;
  return CRVIOS_OK;
}
static int32_t b_get_state(const crvios_estimator* self, crvios_state* out) {
  broken_instance* b = self_of(self);
  if (out == NULL) return CRVIOS_ERR_INVALID_ARGUMENT;
  if (!b->have_state) {
    memset(out, 0, sizeof *out);
    out->struct_size = sizeof *out;
    return CRVIOS_NOT_READY;
  }
  *out = b->state;
  return CRVIOS_OK;
}
static int32_t b_get_frame_stats(const crvios_estimator* self, crvios_frame_stats* out) {
  (void)self;
  (void)out;
  return CRVIOS_NOT_READY;
}
static uint32_t b_last_error(const crvios_estimator* self, char* buffer, uint32_t size) {
  (void)self;
  if (buffer != NULL && size > 0) buffer[0] = '\0';
  return 0;
}
static const void* b_get_extension(const crvios_estimator* self, const char* id) {
  (void)self;
  (void)id;
  return NULL;
}

static const crvios_plugin_descriptor k_descriptor = {
    sizeof(crvios_plugin_descriptor), CRVIOS_KIND_ESTIMATOR, "broken_estimator", "Broken estimator (test fixture)",
    "" /* F1 */, "crvios", "Deliberately faulty plugin for the conformance suite's self-test. Do not use."};

static int32_t lib_init(const crvios_host* host) {
  (void)host;
  return CRVIOS_OK;
}
static void lib_deinit(void) {}
static uint32_t lib_plugin_count(void) { return 1; }
static const crvios_plugin_descriptor* lib_plugin_descriptor(uint32_t index) {
  return index == 0 ? &k_descriptor : NULL;
}
static const crvios_estimator* lib_create_estimator(const char* id, const crvios_estimator_config* config,
                                                    char* error, uint32_t error_size) {
  broken_instance* b;
  (void)config;
  /* F7: prefix comparison. */
  if (id == NULL || strncmp(id, "broken_estimator", strlen("broken_estimator")) != 0) {
    if (error != NULL && error_size > 0) error[0] = '\0';
    return NULL;
  }
  b = (broken_instance*)calloc(1, sizeof *b);
  if (b == NULL) return NULL;
  b->values[0] = k_params[0].default_value;
  b->values[1] = k_params[1].default_value;
  b->vtable.struct_size = sizeof b->vtable;
  b->vtable.plugin_data = b;
  b->vtable.destroy = b_destroy;
  b->vtable.param_count = b_param_count;
  b->vtable.param_info = b_param_info;
  b->vtable.param_get = b_param_get;
  b->vtable.param_set = b_param_set;
  b->vtable.start = b_start;
  b->vtable.add_imu = b_add_imu;
  b->vtable.add_frame = b_add_frame;
  b->vtable.get_state = b_get_state;
  b->vtable.get_frame_stats = b_get_frame_stats;
  b->vtable.last_error = b_last_error;
  b->vtable.get_extension = b_get_extension;
  return &b->vtable;
}
static const crvios_policy* lib_create_policy(const char* id, const crvios_policy_config* config, char* error,
                                              uint32_t error_size) {
  (void)id;
  (void)config;
  if (error != NULL && error_size > 0) error[0] = '\0';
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
