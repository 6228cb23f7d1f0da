# The guidance cycle that ties perception, map, gaze and planning together (seed 000 Fig. 1).
add_library(guidance_cycle guidance.cpp)
add_library(guidance::cycle ALIAS guidance_cycle)
target_include_directories(guidance_cycle PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(guidance_cycle PUBLIC guidance::core guidance::perception guidance::map guidance::planning guidance::gaze)
walkguide_warnings(guidance_cycle)
