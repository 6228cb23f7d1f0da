# Browser tests: Playwright (playwright-core from web/node_modules) drives Debian's Chromium headless
# against a real guidanced on a free loopback port. They need `npm ci && npm run build` in web/ first;
# without those (or without node, chromium or guidanced) they are skipped, except under CI=1 where a
# missing piece fails them.
find_program(WALKGUIDE_NODE node)
if(NOT WALKGUIDE_NODE OR NOT TARGET guidanced)
  message(STATUS "browser tests: not registered (node: '${WALKGUIDE_NODE}', guidanced target: missing?)")
  return()
endif()

set(_browser_env
  "WALKGUIDE_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "WALKGUIDE_GUIDANCED=$<TARGET_FILE:guidanced>"
  "WALKGUIDE_WEB_ROOT=${PROJECT_SOURCE_DIR}/web/dist"
  "WALKGUIDE_ARTIFACTS=${CMAKE_BINARY_DIR}/artifacts")

foreach(name dashboard perf)
  add_test(NAME browser_${name}
           COMMAND ${WALKGUIDE_NODE} --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/${name}.test.mjs)
  set_tests_properties(browser_${name} PROPERTIES
    ENVIRONMENT "${_browser_env}"
    LABELS browser
    SKIP_RETURN_CODE 77
    RESOURCE_LOCK walkguide_browser
    TIMEOUT 1800)
endforeach()
# The frame rate is the page's alone on this machine: no other test beside it.
set_tests_properties(browser_perf PROPERTIES RUN_SERIAL TRUE)
