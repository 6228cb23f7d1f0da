# libFuzzer targets (configure with -DWALKGUIDE_FUZZ=ON and CXX=clang++); each folder checks it.
add_subdirectory(scenario)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/server/CMakeLists.txt)
  add_subdirectory(server)
endif()
