# Image processing of seed 000 section 3 and seed 001 section 3. Depends on the core types only,
# never on sim/: the same code runs on images from any renderer or a real camera.
add_library(guidance_perception
  lines.cpp
  scene.cpp
  classify.cpp
  stereo.cpp
  tracker.cpp
  perception.cpp
  debug.cpp)
add_library(guidance::perception ALIAS guidance_perception)
target_include_directories(guidance_perception PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(guidance_perception PUBLIC guidance::core guidance::geometry opencv_core opencv_imgproc Eigen3::Eigen)
walkguide_warnings(guidance_perception)
