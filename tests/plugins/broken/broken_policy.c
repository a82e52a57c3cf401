/* crvios_broken_policy: a deliberately faulty POLICY library for the
 * conformance suite's own tests (broken.c is the estimator counterpart).
 * Everything else follows the ABI, so that the suite must name exactly:
 *   P1 not deterministic: its decisions depend on a counter shared by all
 *      instances of the process, so two fresh instances fed the same inputs
 *      decide differently;
 *   P2 asks for parameters the estimator did not declare
 *      ("frontend.max_feature", misspelled) and for values outside the
 *      declared bounds (backend.max_iterations = 1000).
 * Built outside the plugin directory; never install or use it. */
#include <crvios/crvios.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* P1: process-wide state, the fault. */
static uint64_t g_decisions = 0;

typedef struct bp_instance {
  crvios_policy vtable;
  int started;
  int decided;
  uint64_t last_index;
  char error[CRVIOS_TEXT_SIZE];
} bp_instance;

static bp_instance* self_of(const crvios_policy* self) { return (bp_instance*)self->plugin_data; }

static int32_t fail(bp_instance* p, int32_t status, const char* why) {
  snprintf(p->error, sizeof p->error, "%s", why);
  return status;
}

static void clear_decision(crvios_decision* d) {
  d->drop = 0;
  d->reason[0] = '\0';
  d->change_count = 0;
  d->diagnostic_count = 0;
}

static void bp_destroy(const crvios_policy* self) { free(self_of(self)); }
/* No parameters of its own: the parameter checks have nothing to flag. */
static uint32_t bp_param_count(const crvios_policy* self) {
  (void)self;
  return 0;
}
static int32_t bp_param_info(const crvios_policy* self, uint32_t index, crvios_param_info* out) {
  (void)self;
  (void)index;
  return out == NULL ? CRVIOS_ERR_INVALID_ARGUMENT : CRVIOS_ERR_UNKNOWN_ID;
}
static int32_t bp_param_get(const crvios_policy* self, const char* id, double* value) {
  (void)self;
  (void)id;
  return value == NULL ? CRVIOS_ERR_INVALID_ARGUMENT : CRVIOS_ERR_UNKNOWN_ID;
}
static int32_t bp_param_set(const crvios_policy* self, const char* id, double value) {
  (void)id;
  (void)value;
  return fail(self_of(self), CRVIOS_ERR_UNKNOWN_ID, "broken_policy has no parameters");
}

static int32_t bp_start(const crvios_policy* self, const crvios_policy_context* context, crvios_decision* initial) {
  bp_instance* p = self_of(self);
  if (p->started) return fail(p, CRVIOS_ERR_BAD_STATE, "start called twice");
  if (context == NULL || initial == NULL) return fail(p, CRVIOS_ERR_INVALID_ARGUMENT, "NULL context or decision");
  clear_decision(initial);
  p->started = 1;
  return CRVIOS_OK;
}

static int32_t bp_add_imu(const crvios_policy* self, const crvios_imu_sample* s) {
  bp_instance* p = self_of(self);
  int k;
  if (!p->started) return fail(p, CRVIOS_ERR_BAD_STATE, "add_imu before start");
  if (s == NULL) return fail(p, CRVIOS_ERR_INVALID_ARGUMENT, "NULL IMU sample");
  for (k = 0; k < 3; ++k)
    if (!isfinite(s->gyro_i[k]) || !isfinite(s->accel_i[k]))
      return fail(p, CRVIOS_ERR_INVALID_ARGUMENT, "non-finite IMU sample");
  return CRVIOS_OK;
}

static int32_t bp_add_resource(const crvios_policy* self, const crvios_resource_sample* s) {
  bp_instance* p = self_of(self);
  if (!p->started) return fail(p, CRVIOS_ERR_BAD_STATE, "add_resource before start");
  if (s == NULL || !isfinite(s->core_usage_percent) || !isfinite(s->process_usage_percent))
    return fail(p, CRVIOS_ERR_INVALID_ARGUMENT, "NULL or non-finite resource sample");
  return CRVIOS_OK;
}

static int32_t bp_decide(const crvios_policy* self, const crvios_frame_context* frame, crvios_decision* out) {
  bp_instance* p = self_of(self);
  if (!p->started) return fail(p, CRVIOS_ERR_BAD_STATE, "decide before start");
  if (frame == NULL || out == NULL) return fail(p, CRVIOS_ERR_INVALID_ARGUMENT, "NULL frame context or decision");
  if (p->decided) return fail(p, CRVIOS_ERR_BAD_STATE, "decide again before frame_done");
  clear_decision(out);
  ++g_decisions;
  if (frame->estimator_status != CRVIOS_TRACKING_INITIALIZING && g_decisions % 7 == 3) { /* P1 */
    out->drop = 1;
    snprintf(out->reason, sizeof out->reason, "broken_policy: decision %llu", (unsigned long long)g_decisions);
  }
  if (frame->frame_index % 50 == 20 && out->changes != NULL && out->change_capacity >= 2) { /* P2 */
    snprintf(out->changes[0].id, sizeof out->changes[0].id, "%s", "frontend.max_feature");
    out->changes[0].value = 100.0;
    snprintf(out->changes[1].id, sizeof out->changes[1].id, "%s", CRVIOS_PARAM_BACKEND_MAX_ITERATIONS);
    out->changes[1].value = 1000.0;
    out->change_count = 2;
  }
  p->decided = 1;
  p->last_index = frame->frame_index;
  return CRVIOS_OK;
}

static int32_t bp_frame_done(const crvios_policy* self, const crvios_frame_outcome* outcome) {
  bp_instance* p = self_of(self);
  if (!p->started) return fail(p, CRVIOS_ERR_BAD_STATE, "frame_done before start");
  if (outcome == NULL) return fail(p, CRVIOS_ERR_INVALID_ARGUMENT, "NULL outcome");
  if (!p->decided || outcome->frame_index != p->last_index)
    return fail(p, CRVIOS_ERR_BAD_STATE, "frame_done without a matching decide");
  p->decided = 0;
  return CRVIOS_OK;
}

static uint32_t bp_last_error(const crvios_policy* self, char* buffer, uint32_t size) {
  const char* e = self_of(self)->error;
  if (buffer != NULL && size > 0) snprintf(buffer, size, "%s", e);
  return (uint32_t)strlen(e);
}
static const void* bp_get_extension(const crvios_policy* self, const char* id) {
  (void)self;
  (void)id;
  return NULL;
}

static const crvios_plugin_descriptor k_descriptor = {
    sizeof(crvios_plugin_descriptor), CRVIOS_KIND_POLICY, "broken_policy", "Broken policy (test fixture)", "1.0.0",
    "crvios", "Deliberately faulty policy for the conformance suite's self-test. Do not use."};

static void write_error(char* error, uint32_t size, const char* what) {
  if (error != NULL && size > 0) snprintf(error, size, "%s", what);
}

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
  (void)id;
  (void)config;
  write_error(error, error_size, "crvios_broken_policy has no estimator");
  return NULL;
}
static const crvios_policy* lib_create_policy(const char* id, const crvios_policy_config* config, char* error,
                                              uint32_t error_size) {
  bp_instance* p;
  if (id == NULL || strcmp(id, "broken_policy") != 0) {
    write_error(error, error_size, "no policy with this id in crvios_broken_policy");
    return NULL;
  }
  if (config == NULL || config->config_json == NULL) {
    write_error(error, error_size, "NULL config");
    return NULL;
  }
  p = (bp_instance*)calloc(1, sizeof *p);
  if (p == NULL) {
    write_error(error, error_size, "out of memory");
    return NULL;
  }
  p->vtable.struct_size = sizeof p->vtable;
  p->vtable.plugin_data = p;
  p->vtable.destroy = bp_destroy;
  p->vtable.param_count = bp_param_count;
  p->vtable.param_info = bp_param_info;
  p->vtable.param_get = bp_param_get;
  p->vtable.param_set = bp_param_set;
  p->vtable.start = bp_start;
  p->vtable.add_imu = bp_add_imu;
  p->vtable.add_resource = bp_add_resource;
  p->vtable.decide = bp_decide;
  p->vtable.frame_done = bp_frame_done;
  p->vtable.last_error = bp_last_error;
  p->vtable.get_extension = bp_get_extension;
  return &p->vtable;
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
