/* crvios_abi2_only: a library whose entry speaks only ABI version 2, which
 * this host does not; the host must refuse it with a message naming both
 * versions. It has no plugins: nothing past the negotiation is ever used. */
#include <crvios/crvios.h>

#include <stddef.h>

CRVIOS_EXPORT int32_t crvios_entry(uint32_t host_abi_min, uint32_t host_abi_max, uint32_t* abi_spoken,
                                   const crvios_library** library) {
  (void)host_abi_min;
  (void)host_abi_max;
  if (abi_spoken == NULL || library == NULL) return CRVIOS_ERR_INVALID_ARGUMENT;
  *abi_spoken = 2u;
  *library = NULL;
  return CRVIOS_ERR_UNSUPPORTED;
}
