crvios_add_policy(region_init LOGIC ${CMAKE_CURRENT_SOURCE_DIR}/region_init.cpp LINK nlohmann_json::nlohmann_json)
