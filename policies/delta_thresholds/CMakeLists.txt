crvios_add_policy(delta_thresholds LOGIC ${CMAKE_CURRENT_SOURCE_DIR}/delta_thresholds.cpp LINK nlohmann_json::nlohmann_json)
