# Browser tests (label "browser"): node drives headless Debian Chromium through playwright-core
# (installed by `npm ci` in web/). The server tests run a real bc-server process on the twin.
find_program(NODE_EXECUTABLE node)
if(NOT NODE_EXECUTABLE)
  # Still registered, so the lost coverage shows: each test skips (77), or fails under
  # BC_REQUIRE_ALL_TESTS=1 (.ci/run).
  message(WARNING "node not found: the browser tests will skip (fail under BC_REQUIRE_ALL_TESTS=1)")
  foreach(script test_e2e.mjs test_rig_order.mjs test_command_latency.mjs test_storage.mjs test_units.mjs test_report_page.mjs)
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

# A browser test against bc-server: serial (the wall-clock twin and the browser share the cores with
# whatever else runs), skipped (exit 77) while the server binary does not exist.
function(bc_browser_server_test script timeout_s)
  bc_add_script_test(${NODE_EXECUTABLE} ${script})
  set_tests_properties(${BC_TEST_NAME} PROPERTIES
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    TIMEOUT ${timeout_s}
    SKIP_RETURN_CODE 77
    ENVIRONMENT "BC_SERVER_BIN=${bc_server_bin};PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1"
    RUN_SERIAL TRUE)
endfunction()

bc_browser_server_test(test_e2e.mjs 300)
# The rig badge never goes back to an older state while REST answers arrive 400 ms late.
bc_browser_server_test(test_rig_order.mjs 120)
# Lift up, Land and TRIP leave the browser within 200 ms of the click with both cores busy.
bc_browser_server_test(test_command_latency.mjs 120)
# With a 2 MB sample budget, lift-ups evict the oldest run: the UI shows use / budget, the evicted
# run as evicted and plotted from its summary, pins and unpins (also those arriving by the stream),
# a recording stopped at the budget.
bc_browser_server_test(test_storage.mjs 180)

# The UI's pure functions and widgets (telemetry decoder, decimation, strip chart, ordering rules,
# pole parser, samples adapter) in the same headless Chromium; needs no server.
bc_add_script_test(${NODE_EXECUTABLE} test_units.mjs)
set_tests_properties(${BC_TEST_NAME} PROPERTIES
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  TIMEOUT 120
  ENVIRONMENT "PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1")
# The Commissioning report page shows, selects and prints the server's report.
bc_browser_server_test(test_report_page.mjs 120)
