# The estimator glue is plugin code, not a host module: its tests link the
# shared estimator library only.
set_property(TARGET test_${module} PROPERTY LINK_LIBRARIES crvios_doctest_main crvios_estimator_common)
