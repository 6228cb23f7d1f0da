# libFuzzer target for the scenario, robot and camera loaders (only with -DWALKGUIDE_FUZZ=ON and clang).
# Run: build/tests/fuzz/scenario/fuzz_scenario -max_total_time=60 sim/scenarios/ sim/robots/
if(WALKGUIDE_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_executable(fuzz_scenario fuzz_scenario.cpp)
  target_link_libraries(fuzz_scenario PRIVATE sim::files)
  target_compile_options(fuzz_scenario PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_scenario PRIVATE -fsanitize=fuzzer,address,undefined)
  walkguide_warnings(fuzz_scenario)
endif()
