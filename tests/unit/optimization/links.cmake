# The optimization tests link the library under test only (not the host):
# it is the one target with Ceres.
set_property(TARGET test_${module} PROPERTY LINK_LIBRARIES crvios_doctest_main crvios_optimization)
