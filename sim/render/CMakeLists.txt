# The camera renderer: what the stereo pair sees of the true scene (docs/renderer.md).
add_library(sim_render render.cpp)
add_library(sim::render ALIAS sim_render)
target_include_directories(sim_render PUBLIC ${PROJECT_SOURCE_DIR})
# sim::world is defined after this folder in sim/CMakeLists.txt; target names resolve at generate time.
target_link_libraries(sim_render PUBLIC sim::world guidance::geometry Eigen3::Eigen opencv_core opencv_imgproc)
walkguide_warnings(sim_render)
# The sample loops (box downsampling, depth-tested spans) need the vectoriser to meet the 8 ms budget.
target_compile_options(sim_render PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O3>)
