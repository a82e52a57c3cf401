target_link_libraries(test_${module} PRIVATE crvios_estimator_common msckf_core)
