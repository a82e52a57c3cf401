# sim writes its sequences with the dataset module's EuRoC writers and reads
# --trajectory files with the eval module's trajectory reader.
set(CRVIOS_MODULE_DEPS dataset eval)
# It renders through the estimators' own camera model (plugins/common), so
# that there is one implementation of the projection and its inverse. That
# library is static and PIC; its hidden visibility only matters inside a
# plugin's .so and is harmless in the crvios executable.
target_link_libraries(crvios_host_sim PUBLIC crvios::estimator_common)
