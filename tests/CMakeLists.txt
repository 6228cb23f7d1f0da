include(GoogleTest)

# walkguide_test(name SOURCES... LIBS...): one gtest binary registered with ctest.
function(walkguide_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  walkguide_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "WALKGUIDE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# walkguide_bench(name SOURCES... LIBS...): a Google Benchmark binary; ctest runs it briefly (label bench)
# so that it cannot rot; the full numbers come from deploy/bench.
function(walkguide_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark)
  walkguide_warnings(${name})
  add_test(NAME ${name} COMMAND ${name} --benchmark_min_time=0.01)
  set_tests_properties(${name} PROPERTIES LABELS bench ENVIRONMENT "WALKGUIDE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

add_subdirectory(geometry)
add_subdirectory(sim)
add_subdirectory(perception)
add_subdirectory(planning)
add_subdirectory(server)
add_subdirectory(scenario)
add_subdirectory(browser)
