# guidanced tests: a real daemon on a loopback port, real HTTP/WebSocket clients (client.h).
walkguide_test(server_test SOURCES server_test.cpp LIBS server::core)
target_compile_definitions(server_test PRIVATE GUIDANCED_PATH="$<TARGET_FILE:guidanced>")
add_dependencies(server_test guidanced)

walkguide_test(server_handler_test SOURCES handler_test.cpp LIBS server::core)

# Load benchmark (own client, bounded in time). The short run is part of ctest (label bench); the
# 60 s memory run only with `ctest -C soak -L bench` (it has the soak configuration).
add_executable(guidanced_load load_bench.cpp)
target_link_libraries(guidanced_load PRIVATE server::core Threads::Threads)
target_compile_definitions(guidanced_load PRIVATE GUIDANCED_PATH="$<TARGET_FILE:guidanced>")
walkguide_warnings(guidanced_load)
add_dependencies(guidanced_load guidanced)
add_test(NAME guidanced_load_quick COMMAND guidanced_load --duration 2 --soak 0)
set_tests_properties(guidanced_load_quick PROPERTIES LABELS bench ENVIRONMENT "WALKGUIDE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
add_test(NAME guidanced_load_soak COMMAND guidanced_load --duration 10 --soak 60 CONFIGURATIONS soak)
set_tests_properties(guidanced_load_soak PROPERTIES LABELS bench TIMEOUT 300 ENVIRONMENT "WALKGUIDE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
