/*
 * crvios plugin ABI -- status codes, versions, common macros.
 *
 * Every function of the ABI that can fail returns an int32_t status:
 *   0        success,
 *   > 0      informational (the call did what it could; e.g. not ready yet),
 *   < 0      error (the call had no effect unless its documentation says otherwise).
 *
 * This header is C11 and C++17 clean and depends only on <stdint.h>.
 */
#ifndef CRVIOS_STATUS_H
#define CRVIOS_STATUS_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ABI version spoken by this header. The host offers a closed range
 * [min, max] of ABI versions; a plugin library answers with one of them or
 * refuses. Struct layouts published for one ABI version never change; fields
 * are only appended (guarded by struct_size) and new capability comes as
 * extensions looked up by versioned string id. */
#define CRVIOS_ABI_VERSION 1u

/* Name of the one symbol a plugin library exports (see entry.h). */
#define CRVIOS_ENTRY_SYMBOL "crvios_entry"

#define CRVIOS_OK 0
/* The call succeeded but has nothing to report yet (e.g. no state before
 * the estimator has initialized). */
#define CRVIOS_NOT_READY 1

#define CRVIOS_ERR_INVALID_ARGUMENT (-1) /* NULL where a value is required, NaN, bad size */
#define CRVIOS_ERR_UNKNOWN_ID (-2)       /* no parameter / plugin / extension with this id */
#define CRVIOS_ERR_OUT_OF_RANGE (-3)     /* value outside [min, max] or not an integer for an integer parameter */
#define CRVIOS_ERR_BAD_STATE (-4)        /* not allowed in the instance's current state */
#define CRVIOS_ERR_UNSUPPORTED (-5)      /* version, pixel format, camera count ... not supported */
#define CRVIOS_ERR_OUT_OF_ORDER (-6)     /* timestamp not after the previous one */
#define CRVIOS_ERR_BAD_CONFIG (-7)       /* configuration JSON invalid for this plugin */
#define CRVIOS_ERR_BUFFER_TOO_SMALL (-8) /* caller buffer too small; output truncated */
#define CRVIOS_ERR_INTERNAL (-9)         /* the plugin failed internally; the instance stays usable */

/* Plugin kinds, stored in uint32_t fields. */
#define CRVIOS_KIND_ESTIMATOR 1u
#define CRVIOS_KIND_POLICY 2u

/* Sizes of the fixed character buffers used across the ABI (including the
 * terminating NUL). */
#define CRVIOS_ID_SIZE 64u
#define CRVIOS_NAME_SIZE 96u
#define CRVIOS_UNIT_SIZE 24u
#define CRVIOS_TEXT_SIZE 256u

#if defined(_WIN32)
#define CRVIOS_EXPORT __declspec(dllexport)
#elif defined(__GNUC__) || defined(__clang__)
#define CRVIOS_EXPORT __attribute__((visibility("default")))
#else
#define CRVIOS_EXPORT
#endif

#ifdef __cplusplus
}
#endif

#endif /* CRVIOS_STATUS_H */
