cmake_minimum_required(VERSION 3.25)
project(walkguide VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(WALKGUIDE_WERROR "Treat warnings as errors (on in CI)" OFF)
option(WALKGUIDE_TESTS "Build tests and benchmarks" ON)
option(WALKGUIDE_FUZZ "Build libFuzzer targets (needs clang)" OFF)

# Warnings are private to each target; this helper keeps them uniform.
function(walkguide_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wno-missing-field-initializers)
  if(WALKGUIDE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Bullet REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

add_compile_definitions(WALKGUIDE_VERSION="${PROJECT_VERSION}")

add_subdirectory(guidance)
add_subdirectory(sim)
add_subdirectory(server)

if(WALKGUIDE_TESTS)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
