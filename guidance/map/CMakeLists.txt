# The local environment map (seed 000 section 2).
add_library(guidance_map local_map.cpp)
add_library(guidance::map ALIAS guidance_map)
target_include_directories(guidance_map PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(guidance_map PUBLIC guidance::core guidance::geometry)
walkguide_warnings(guidance_map)
