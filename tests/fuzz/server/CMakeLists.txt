# libFuzzer target on the pure request handler. Built only with -DWALKGUIDE_FUZZ=ON and clang, e.g.
#   CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DWALKGUIDE_FUZZ=ON \
#     -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined,fuzzer-no-link" -DWALKGUIDE_TESTS=OFF
#   cmake --build build-fuzz --target fuzz_server_handler
#   build-fuzz/tests/fuzz/server/fuzz_server_handler tests/server/corpus -max_total_time=300
if(WALKGUIDE_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_executable(fuzz_server_handler fuzz_handler.cpp)
  target_link_libraries(fuzz_server_handler PRIVATE server::handler)
  target_compile_options(fuzz_server_handler PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_server_handler PRIVATE -fsanitize=fuzzer,address,undefined)
  walkguide_warnings(fuzz_server_handler)
endif()
