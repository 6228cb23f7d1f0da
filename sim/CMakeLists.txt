add_subdirectory(files)
add_subdirectory(render)

# The true world, the step executor, evaluation and the runner that drives a guidance against them.
add_library(sim_world geometry.cpp evaluate.cpp world.cpp nominal_walker.cpp result.cpp runner.cpp walkers.cpp generate.cpp)
add_library(sim::world ALIAS sim_world)
target_include_directories(sim_world PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sim_world PUBLIC guidance::core sim::files nlohmann_json::nlohmann_json Eigen3::Eigen
                                PRIVATE sim_render guidance::cycle Threads::Threads)
walkguide_warnings(sim_world)

# The headless runner (CONTRACT.md section 3).
add_executable(guidance-sim tool/guidance_sim.cpp tool/verbs.cpp tool/analyze.cpp tool/figures.cpp)
target_link_libraries(guidance-sim PRIVATE sim::world sim::files sim_render guidance::perception server::handler opencv_imgcodecs Threads::Threads)
walkguide_warnings(guidance-sim)
