#include "c_params.h"

#include <math.h>
#include <string.h>

void c_params_init(c_params* p, const crvios_param_info* infos, double* values, uint32_t count) {
  uint32_t i;
  p->infos = infos;
  p->values = values;
  p->count = count;
  for (i = 0; i < count; ++i) values[i] = infos[i].default_value;
}

int32_t c_params_info(const c_params* p, uint32_t index, crvios_param_info* out) {
  uint32_t n;
  if (out == NULL || out->struct_size == 0) return CRVIOS_ERR_INVALID_ARGUMENT;
  if (index >= p->count) return CRVIOS_ERR_UNKNOWN_ID;
  /* An older host may pass a shorter struct: write no more than it has. */
  n = out->struct_size < sizeof(crvios_param_info) ? out->struct_size : (uint32_t)sizeof(crvios_param_info);
  memcpy(out, &p->infos[index], n);
  out->struct_size = n;
  return CRVIOS_OK;
}

int c_params_find(const c_params* p, const char* id) {
  uint32_t i;
  if (id == NULL) return -1;
  for (i = 0; i < p->count; ++i)
    if (strcmp(p->infos[i].id, id) == 0) return (int)i;
  return -1;
}

int32_t c_params_get(const c_params* p, const char* id, double* value) {
  int i;
  if (value == NULL) return CRVIOS_ERR_INVALID_ARGUMENT;
  i = c_params_find(p, id);
  if (i < 0) return CRVIOS_ERR_UNKNOWN_ID;
  *value = p->values[i];
  return CRVIOS_OK;
}

int32_t c_params_set(c_params* p, const char* id, double value, int started, char* error, uint32_t error_size) {
  const crvios_param_info* info;
  int i = c_params_find(p, id);
  if (i < 0) {
    c_copy_text(error, error_size, "unknown parameter id");
    return CRVIOS_ERR_UNKNOWN_ID;
  }
  info = &p->infos[i];
  if (!isfinite(value) || value < info->min_value || value > info->max_value) {
    c_copy_text(error, error_size, "parameter value outside its range");
    return CRVIOS_ERR_OUT_OF_RANGE;
  }
  if (info->type == CRVIOS_PARAM_INTEGER && floor(value) != value) {
    c_copy_text(error, error_size, "integer parameter given a fractional value");
    return CRVIOS_ERR_OUT_OF_RANGE;
  }
  if (started && info->mutability == CRVIOS_PARAM_BEFORE_START) {
    c_copy_text(error, error_size, "parameter may change only before start");
    return CRVIOS_ERR_BAD_STATE;
  }
  p->values[i] = value;
  return CRVIOS_OK;
}

uint32_t c_copy_text(char* dst, uint32_t dst_size, const char* src) {
  size_t len = strlen(src);
  if (dst != NULL && dst_size > 0) {
    size_t n = len < dst_size - 1 ? len : dst_size - 1;
    memcpy(dst, src, n);
    dst[n] = '\0';
  }
  return (uint32_t)len;
}
