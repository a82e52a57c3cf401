# The tests of the shared estimator code (plugins/common): front-end, IMU,
# triangulation, null space. The real-frame test also uses the host's built-in
# EuRoC calibration (crvios_host_core); the IMU tests use the shared test
# motion (crvios_test_support, header-only part).
target_link_libraries(test_${module} PRIVATE crvios_estimator_common crvios_host_core crvios_test_support)
