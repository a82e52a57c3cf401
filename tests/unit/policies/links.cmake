# The policies are plugins, not host modules: their tests link the policies'
# logic libraries (tested as classes) and, for the composition of policies,
# only the host's plugin_host module (its policy chain), not the whole host;
# they load the built plugins once each through the C ABI with dlopen.
set_property(TARGET test_policies PROPERTY LINK_LIBRARIES crvios_doctest_main crvios_policy_region_init_logic
  crvios_policy_agility_dropper_logic crvios_policy_delta_thresholds_logic crvios_policy_deadline_logic
  crvios_host_plugin_host
  nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
add_dependencies(test_policies region_init agility_dropper delta_thresholds deadline)
target_compile_definitions(test_policies PRIVATE CRVIOS_POLICY_PLUGIN_DIR="${CRVIOS_PLUGIN_OUTPUT_DIR}"
  CRVIOS_POLICY_SOURCE_DIR="${PROJECT_SOURCE_DIR}/policies")
