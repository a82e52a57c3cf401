crvios_add_policy(agility_dropper LOGIC ${CMAKE_CURRENT_SOURCE_DIR}/agility_dropper.cpp LINK nlohmann_json::nlohmann_json)
