# `crvios bench` on a short sequence it renders itself (crvios sim, 4 s): the
# command runs end to end through the offline and the real-time player and
# prints finite numbers. A smoke test of the benchmark, not a timed test: no
# time is compared with anything. Needs the msckf plugin from the build tree.
add_test(NAME bench.smoke
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bench_smoke.py $<TARGET_FILE:crvios>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/smoke)
set_tests_properties(bench.smoke PROPERTIES LABELS bench TIMEOUT 300)
crvios_test_cost(bench.smoke)
