walkguide_test(guidance_sim_test SOURCES tool_test.cpp LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(guidance_sim_test PRIVATE GUIDANCE_SIM="$<TARGET_FILE:guidance-sim>")
add_dependencies(guidance_sim_test guidance-sim)
