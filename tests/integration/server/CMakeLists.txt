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
# The database's disk fills up while landed, levitating, rotating, identifying: rotor stays up, failures named.
# Mounts a 32 MiB tmpfs (root); skipped with a message where it cannot.
bc_add_server_process_test(test_storage_full.py TIMEOUT 120 SKIP_RETURN_CODE 77)
# Each lift-up run records exactly its own window: lift → trip → reset → lift → land → lift on the twin.
bc_add_server_process_test(test_run_windows.py TIMEOUT 300)
# Refused lift-ups change nothing (also racing a trip); a slow loop answers for real, or 504, never 409.
bc_add_server_process_test(test_command_answers.py TIMEOUT 300)
# SIGTERM / kill -9 and restart: the active gain set is loaded (or cleared with a reason); runs aborted with cause.
bc_add_server_process_test(test_restart_recovery.py TIMEOUT 300)
# SIGKILL while landed, lifting, levitating, rotating and identifying: nothing committed lost, the
# recording runs aborted with the cause at restart, integrity_check ok (docs/faults.md).
bc_add_server_process_test(test_sigkill_recording.py TIMEOUT 120)
# Repeated channels and bad WebSocket handshakes are problem+json; trips reach the loop under 8 heavy readers.
bc_add_server_process_test(test_heavy_reads.py TIMEOUT 600 RUN_SERIAL TRUE)
# Jobs: bounded model ranges, cancellation, per-job time limit.
bc_add_server_process_test(test_job_limits.py TIMEOUT 300)
# The run-window sequence over EtherCAT: bc-server --rig ethercat against ecat-virtual-rig on a veth
# pair in the test's own network namespace (lockstep).
if(TARGET ecat-virtual-rig)
  add_test(NAME server_run_windows_ethercat
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_run_windows.py
            --server $<TARGET_FILE:bc-server> --repo ${PROJECT_SOURCE_DIR} --ecat-rig $<TARGET_FILE:ecat-virtual-rig>)
  set_tests_properties(server_run_windows_ethercat PROPERTIES LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
# Storage soak: lift-ups and identifications on the twin in virtual time record more than three
# times a 25 MB budget; use never passes budget + one chunk, pins and permanent data stay.
bc_add_server_process_test(test_storage_soak.py TIMEOUT 600)
# The commissioning report: the twin commissioned over REST (model → design → simulated and rig
# lift-up → land); JSON and HTML quote the API's figures, missing sections say so, deterministic.
bc_add_server_process_test(test_report.py TIMEOUT 300)
