# One library target per folder, each with a guidance:: alias.
add_subdirectory(geometry)
add_subdirectory(perception)
add_subdirectory(map)
add_subdirectory(planning)
add_subdirectory(gaze)
add_subdirectory(core)
add_subdirectory(cycle)
