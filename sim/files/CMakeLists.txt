# Placeholder until the loaders land: the scenario header only.
add_library(sim_files INTERFACE)
add_library(sim::files ALIAS sim_files)
target_include_directories(sim_files INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(sim_files INTERFACE guidance::core)
