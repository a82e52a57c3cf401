# The named coefficient tables (tables/<name>.json) go to
# <datadir>/crvios/region_init/tables, in the build tree as after install;
# the plugin finds them relative to its own folder (see table_files.hpp).
set(region_tables_data_dir ${CMAKE_INSTALL_DATADIR}/crvios/region_init/tables)
file(RELATIVE_PATH tables_from_install_plugin_dir ${CMAKE_INSTALL_PREFIX}/${CRVIOS_PLUGIN_INSTALL_DIR}
  ${CMAKE_INSTALL_PREFIX}/${region_tables_data_dir})
file(RELATIVE_PATH tables_from_build_plugin_dir ${CRVIOS_PLUGIN_OUTPUT_DIR} ${CMAKE_BINARY_DIR}/${region_tables_data_dir})
file(GLOB region_tables CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tables/*.json)
foreach(table ${region_tables})
  get_filename_component(name ${table} NAME)
  configure_file(${table} ${CMAKE_BINARY_DIR}/${region_tables_data_dir}/${name} COPYONLY)
endforeach()
install(FILES ${region_tables} DESTINATION ${region_tables_data_dir})

crvios_add_policy(region_init LOGIC ${CMAKE_CURRENT_SOURCE_DIR}/region_init.cpp ${CMAKE_CURRENT_SOURCE_DIR}/table_files.cpp
  LINK nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
target_compile_definitions(crvios_policy_region_init_logic PRIVATE
  CRVIOS_REGION_TABLES_FROM_BUILD_PLUGIN_DIR="${tables_from_build_plugin_dir}"
  CRVIOS_REGION_TABLES_FROM_INSTALL_PLUGIN_DIR="${tables_from_install_plugin_dir}")
