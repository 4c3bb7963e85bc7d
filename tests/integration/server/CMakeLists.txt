# Black-box tests of the real bc-server process on loopback (Python standard library only).
if(NOT TARGET bc-server)
  return()
endif()
find_package(Python3 COMPONENTS Interpreter REQUIRED)

# One test server_<subject> running test_<subject>.py against the built bc-server.
function(bc_add_server_process_test script)
  bc_add_script_test(${Python3_EXECUTABLE} ${script} ARGS --server $<TARGET_FILE:bc-server> --repo ${PROJECT_SOURCE_DIR})
  set_tests_properties(${BC_TEST_NAME} PROPERTIES ${ARGN})
endfunction()

bc_add_server_process_test(test_process.py TIMEOUT 300)
# Slow real-socket WebSocket client + streamed CSV export with bounded memory (server process).
# Wall clock at 50 µs: alone, so another test cannot take its core.
bc_add_server_process_test(test_stream.py TIMEOUT 300 RUN_SERIAL TRUE)
# Step VI through the server: identification, abort, FRF export (csv/mat), retune, rotation runs.
# Its truth: the twin's linearised plant for the configuration the test writes (commission --step twin-frf).
bc_add_server_process_test(test_identification_api.py TIMEOUT 180 ENVIRONMENT "BC_COMMISSION=$<TARGET_FILE:commission>")
# POST /api/rig/rotate `revolutions`: refused values change nothing; 5 turns store 5 turns.
bc_add_server_process_test(test_rotation_revolutions.py TIMEOUT 120)
# The database's disk fills up while a lift-up records: rotor stays up, health degraded, causes named.
# Mounts a 24 MiB tmpfs (root); skipped with a message where it cannot.
bc_add_server_process_test(test_storage_full.py TIMEOUT 120 SKIP_RETURN_CODE 77)
