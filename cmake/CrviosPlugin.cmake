# crvios_add_plugin(<target> SOURCES <src>... [LINK <lib>...])
#
# Builds a plugin shared library the host can load: hidden visibility and a
# version script (CrviosPluginExports.map) so that only crvios_entry is
# exported, no "lib" prefix, placed where the host looks in the build tree
# and installed beside the host.
set(CRVIOS_PLUGIN_EXPORTS_MAP ${CMAKE_CURRENT_LIST_DIR}/CrviosPluginExports.map)
function(crvios_add_plugin target)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE crvios::plugin_api ${ARG_LINK})
  set_target_properties(${target} PROPERTIES
    PREFIX ""
    OUTPUT_NAME "crvios_${target}"
    C_VISIBILITY_PRESET hidden
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${CRVIOS_PLUGIN_OUTPUT_DIR})
  target_link_options(${target} PRIVATE -Wl,--version-script=${CRVIOS_PLUGIN_EXPORTS_MAP})
  # A plugin resolves everything it uses at link time, so a missing library
  # fails the build, not the dlopen. Not with clang's sanitizers: their
  # runtime is linked into executables only, and a plugin's references to it
  # resolve against the host that loads it.
  if(NOT ((CRVIOS_SANITIZE OR CRVIOS_SANITIZE_THREAD) AND CMAKE_CXX_COMPILER_ID MATCHES "Clang"))
    target_link_options(${target} PRIVATE -Wl,--no-undefined)
  endif()
  set_target_properties(${target} PROPERTIES LINK_DEPENDS ${CRVIOS_PLUGIN_EXPORTS_MAP})
  crvios_warnings(${target})
  install(TARGETS ${target} LIBRARY DESTINATION ${CRVIOS_PLUGIN_INSTALL_DIR})
endfunction()
