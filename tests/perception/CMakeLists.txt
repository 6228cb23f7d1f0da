# Perception tests on frames rendered by the sim's renderer (known truth) and one recorded closed-loop frame
# (data/); the library itself never links sim.
walkguide_test(perception_tests
  SOURCES test_lines.cpp test_scene.cpp test_classify.cpp test_robustness.cpp test_tracker.cpp
  LIBS guidance::perception sim::render sim::world opencv_imgcodecs)

# Debug tool for a person: renders a scene, runs the perception and writes the debug image.
add_executable(perception_debug_dump debug_dump.cpp)
target_link_libraries(perception_debug_dump PRIVATE guidance::perception sim::render sim::world opencv_imgcodecs)
walkguide_warnings(perception_debug_dump)

# Speed and accuracy, with OpenCV's LSD and ximgproc's FastLineDetector as baselines (benchmark only:
# the product library does not link them).
find_package(OpenCV REQUIRED COMPONENTS core imgproc ximgproc)
walkguide_bench(perception_bench
  SOURCES bench_perception.cpp
  LIBS guidance::perception sim::render sim::world opencv_ximgproc)
