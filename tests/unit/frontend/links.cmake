# The front-end tests exercise the shared estimator code; the real-frame test
# also uses the host's built-in EuRoC calibration (crvios_host_core).
target_link_libraries(test_${module} PRIVATE crvios_estimator_common crvios_host_core)
