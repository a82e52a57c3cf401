/* The version negotiation of crvios_entry (entry.h) for a fixture library
 * whose fault lies elsewhere: it speaks CRVIOS_ABI_VERSION only. */
#ifndef CRVIOS_TEST_FIXTURE_ENTRY_H
#define CRVIOS_TEST_FIXTURE_ENTRY_H

#include <crvios/crvios.h>

#include <stddef.h>

static inline int32_t fixture_negotiate(uint32_t host_abi_min, uint32_t host_abi_max, uint32_t* abi_spoken,
                                        const crvios_library** library, const crvios_library* table) {
  if (abi_spoken == NULL || library == NULL) return CRVIOS_ERR_INVALID_ARGUMENT;
  *abi_spoken = CRVIOS_ABI_VERSION;
  *library = host_abi_min <= CRVIOS_ABI_VERSION && CRVIOS_ABI_VERSION <= host_abi_max ? table : NULL;
  return *library != NULL ? CRVIOS_OK : CRVIOS_ERR_UNSUPPORTED;
}

#endif
