# scripts/crvios_sweep.py on GNU parallel (interrupted and resumed) and on a
# single-node Slurm started by the test (skipped visibly, exit 77, without
# Slurm; README: scripts/sweep/README.md). The sims are rendered once into
# the cache folder below and shared by the cases.
foreach(case parallel_resume slurm bad_input)
  add_test(NAME sweep.${case}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.py ${case} $<TARGET_FILE:crvios>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sim_cache ${CMAKE_CURRENT_BINARY_DIR}/${case})
  set_tests_properties(sweep.${case} PROPERTIES LABELS "sweep;e2e" SKIP_RETURN_CODE 77 TIMEOUT 300
    RESOURCE_LOCK crvios_sweep_sim_cache)
  crvios_test_cost(sweep.${case})
endforeach()
