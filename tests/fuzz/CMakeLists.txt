# libFuzzer targets (configure with -DWALKGUIDE_FUZZ=ON and CXX=clang++); each folder checks it.
add_subdirectory(scenario)
add_subdirectory(server)
