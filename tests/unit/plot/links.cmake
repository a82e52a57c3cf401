# `crvios plot` on a real run: msckf through the host on a short rendered
# sequence (test support), drawn by scripts/plot_run.py.
target_link_libraries(test_${module} PRIVATE crvios_test_support)
add_dependencies(test_${module} msckf)
