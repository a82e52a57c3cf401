# Support code shared by the tests: rendering a short sequence, running a
# profile through the host on it, reading a run's frames.csv. Tests score
# trajectories with the host's own evaluation (crvios::eval), so that no test
# carries a private TUM reader or alignment.
add_library(crvios_test_support STATIC src/sequences.cpp src/runs.cpp)
target_include_directories(crvios_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(crvios_test_support PUBLIC crvios_host crvios_estimator_common)
crvios_warnings(crvios_test_support)
