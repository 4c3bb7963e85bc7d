# End-to-end browser test (label "browser"): node drives headless Debian Chromium through
# playwright-core (installed by `npm ci` in web/) against a real bc-server process on the twin.
find_program(NODE_EXECUTABLE node)
if(NOT NODE_EXECUTABLE)
  # Still registered, so the lost coverage shows: each test skips (77), or fails under
  # BC_REQUIRE_ALL_TESTS=1 (.ci/run).
  message(WARNING "node not found: the browser tests will skip (fail under BC_REQUIRE_ALL_TESTS=1)")
  foreach(script test_e2e.mjs test_units.mjs)
    bc_add_script_test(node ${script} MISSING "node not found (scripts/install-deps.sh installs it)")
  endforeach()
  return()
endif()
if(DEFINED ENV{BC_SERVER_BIN})
  set(bc_server_bin "$ENV{BC_SERVER_BIN}")
elseif(TARGET bc-server)
  set(bc_server_bin "$<TARGET_FILE:bc-server>")
else()
  set(bc_server_bin "${CMAKE_SOURCE_DIR}/build/release/server/bc-server")
endif()
bc_add_script_test(${NODE_EXECUTABLE} test_e2e.mjs)
set_tests_properties(${BC_TEST_NAME} PROPERTIES
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  TIMEOUT 300
  SKIP_RETURN_CODE 77
  ENVIRONMENT "BC_SERVER_BIN=${bc_server_bin};PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1"
  RUN_SERIAL TRUE)

# The UI's pure functions (telemetry decoder, decimation, pole parser, samples adapter) in the same
# headless Chromium; needs no server.
bc_add_script_test(${NODE_EXECUTABLE} test_units.mjs)
set_tests_properties(${BC_TEST_NAME} PROPERTIES
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  TIMEOUT 120
  ENVIRONMENT "PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1")
