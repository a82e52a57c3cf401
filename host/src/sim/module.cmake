# sim writes its sequences with the dataset module's EuRoC writers and reads
# --trajectory files with the eval module's trajectory reader.
set(CRVIOS_MODULE_DEPS dataset eval)
# It renders through the camera model the estimators use (crvios::core,
# linked by every host module), so that there is one implementation of the
# projection and its inverse.
