# guidanced: routes, sessions, broadcaster, configuration (no algorithms: those live in guidance/ and sim/).

# The OpenAPI document is embedded so that the daemon serves exactly the file in the repository.
set(WALKGUIDE_OPENAPI_SRC ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${WALKGUIDE_OPENAPI_SRC})
file(READ ${WALKGUIDE_OPENAPI_SRC} WALKGUIDE_OPENAPI_TEXT)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/openapi.cpp
     CONTENT "#include \"server/handler.h\"\nnamespace server {\nconst char* const kOpenApiJson = R\"openapi_json(@WALKGUIDE_OPENAPI_TEXT@)openapi_json\";\n}\n"
     @ONLY)

# The pure part (no sockets, no simulator): what the fuzzer links.
add_library(server_handler
  config.cpp
  metrics.cpp
  protocol.cpp
  handler.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/openapi.cpp)
add_library(server::handler ALIAS server_handler)
target_include_directories(server_handler PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(server_handler
  PUBLIC sim::files guidance::core nlohmann_json::nlohmann_json opencv_core
  PRIVATE opencv_imgcodecs)
walkguide_warnings(server_handler)

# Sessions, hub, listener and the daemon around sim::Runner.
add_library(server_core net.cpp daemon.cpp)
add_library(server::core ALIAS server_core)
target_link_libraries(server_core PUBLIC server::handler sim::world Boost::headers PRIVATE Threads::Threads)
walkguide_warnings(server_core)

add_executable(guidanced main.cpp)
target_link_libraries(guidanced PRIVATE server::core)
walkguide_warnings(guidanced)
install(TARGETS guidanced RUNTIME DESTINATION bin)
