# sim writes its sequences with the dataset module's EuRoC writers and reads
# --trajectory files with the eval module's trajectory reader.
set(CRVIOS_MODULE_DEPS dataset eval)
