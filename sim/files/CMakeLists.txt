# Strict loaders for walk-scenario/1, walk-robot/1 and walk-camera/1 (CONTRACT.md sections 1-3),
# and where the shipped robots and scenarios live.
add_library(sim_files files.cpp)
add_library(sim::files ALIAS sim_files)
target_include_directories(sim_files PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sim_files PUBLIC guidance::core guidance::geometry nlohmann_json::nlohmann_json Eigen3::Eigen)
# DataDir() falls back to the source tree's sim/ folder when WALKGUIDE_DATA_DIR is not set.
target_compile_definitions(sim_files PRIVATE WALKGUIDE_SIM_DATA_DIR="${PROJECT_SOURCE_DIR}/sim")
walkguide_warnings(sim_files)
