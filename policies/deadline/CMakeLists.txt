crvios_add_policy(deadline LOGIC ${CMAKE_CURRENT_SOURCE_DIR}/deadline.cpp LINK nlohmann_json::nlohmann_json)
