add_subdirectory(files)
add_subdirectory(render)
add_subdirectory(world)
add_subdirectory(tool)
