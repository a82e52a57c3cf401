# Code shared by the policy plugins: a view of the estimator's declared
# parameters (lookup by canonical id, clamping and rounding to its bounds).
# crvios::core gives every policy the nesting check it runs on its config
# before parsing it.
add_library(crvios_policy_common STATIC src/estimator_params.cpp)
target_include_directories(crvios_policy_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(crvios_policy_common PUBLIC crvios::plugin_api crvios::core)
set_target_properties(crvios_policy_common PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
crvios_warnings(crvios_policy_common)

# crvios_add_policy(<name> LOGIC <src>... [LINK <lib>...]): the policy's logic
# as a static library crvios_policy_<name>_logic (linked by the unit tests)
# and the loadable plugin crvios_<name>.so built from plugin.cpp (exports
# only crvios_entry: crvios_add_plugin's version script).
function(crvios_add_policy name)
  cmake_parse_arguments(ARG "" "" "LOGIC;LINK" ${ARGN})
  add_library(crvios_policy_${name}_logic STATIC ${ARG_LOGIC})
  target_include_directories(crvios_policy_${name}_logic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(crvios_policy_${name}_logic PUBLIC crvios_policy_common ${ARG_LINK})
  set_target_properties(crvios_policy_${name}_logic PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  crvios_warnings(crvios_policy_${name}_logic)
  crvios_add_plugin(${name} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/plugin.cpp LINK crvios_policy_${name}_logic)
endfunction()
