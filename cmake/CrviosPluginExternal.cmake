# crvios_add_external_plugin(<target> <src>...): for plugins built outside
# the crvios tree against the installed package. Hidden visibility so that
# only crvios_entry is exported.
function(crvios_add_external_plugin target)
  add_library(${target} MODULE ${ARGN})
  target_link_libraries(${target} PRIVATE crvios::plugin_api)
  set_target_properties(${target} PROPERTIES PREFIX ""
    C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
endfunction()
