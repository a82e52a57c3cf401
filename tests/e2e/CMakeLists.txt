# End-to-end tests of `crvios run` / `crvios profile check` on the shared
# V1_01_micro (skipped visibly, exit 77, when it is absent). They use the
# C example plugins (target c_examples) found in the build tree.
foreach(case run_default run_policy misspelled killed schema unreadable_png)
  add_test(NAME e2e.${case}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/e2e_run.py ${case} $<TARGET_FILE:crvios>
            ${PROJECT_SOURCE_DIR} ${CRVIOS_SHARED_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/${case})
  set_tests_properties(e2e.${case} PROPERTIES LABELS e2e SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()

# `crvios sim`, `crvios eval` and `crvios run` on real data through the
# command line (issue 3); the same skip rules.
foreach(case micro_clean sim_gt eval_evo plot peer_compare)
  add_test(NAME e2e.sim_eval.${case}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/e2e_sim_eval.py ${case} $<TARGET_FILE:crvios>
            ${PROJECT_SOURCE_DIR} ${CRVIOS_SHARED_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sim_eval_${case})
  set_tests_properties(e2e.sim_eval.${case} PROPERTIES LABELS e2e SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()

# Estimator isolation (issue 13): a plugin crashing or hanging on its N-th
# frame in a worker process (the run completes, restarts counted), the same
# crash in-process (the host dies, as documented), msckf isolated vs not.
foreach(case crash hang in_process_crash msckf)
  add_test(NAME e2e.isolation.${case}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/e2e_isolation.py ${case} $<TARGET_FILE:crvios>
            ${PROJECT_SOURCE_DIR} ${CRVIOS_SHARED_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/isolation_${case}
            ${CRVIOS_BROKEN_PLUGIN_DIR})
  set_tests_properties(e2e.isolation.${case} PROPERTIES LABELS "e2e;isolation" SKIP_RETURN_CODE 77 TIMEOUT 60)
endforeach()
