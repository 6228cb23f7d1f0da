# Value types shared by every stage (header-only until the guidance cycle lands here).
add_library(guidance_core INTERFACE)
add_library(guidance::core ALIAS guidance_core)
target_include_directories(guidance_core INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(guidance_core INTERFACE guidance::geometry opencv_core)
