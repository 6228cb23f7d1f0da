add_subdirectory(files)
add_subdirectory(render)

# The true world, the step executor, evaluation and the runner that drives a guidance against them.
add_library(sim_world geometry.cpp)
add_library(sim::world ALIAS sim_world)
target_include_directories(sim_world PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sim_world PUBLIC guidance::geometry sim::files Eigen3::Eigen)
walkguide_warnings(sim_world)
