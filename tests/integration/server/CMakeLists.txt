# Black-box tests of the real bc-server process on loopback (Python standard library only).
if(TARGET bc-server)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  add_test(NAME server_process_test
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/server_process_test.py
            --server $<TARGET_FILE:bc-server> --repo ${PROJECT_SOURCE_DIR})
  set_tests_properties(server_process_test PROPERTIES LABELS integration TIMEOUT 300)
endif()
if(TARGET bc-server)
  # Slow real-socket WebSocket client + streamed CSV export with bounded memory (server process).
  add_test(NAME server_stream_test
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/server_stream_test.py
            --server $<TARGET_FILE:bc-server> --repo ${PROJECT_SOURCE_DIR})
  # Wall clock at 50 µs: alone, so another test cannot take its core.
  set_tests_properties(server_stream_test PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
endif()
if(TARGET bc-server)
  # Step VI through the server: identification, abort, FRF export (csv/mat), retune, rotation runs.
  add_test(NAME server_identification_test
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_identification_api.py
            --server $<TARGET_FILE:bc-server> --repo ${PROJECT_SOURCE_DIR})
  set_tests_properties(server_identification_test PROPERTIES LABELS integration TIMEOUT 180)
endif()
if(TARGET bc-server)
  # POST /api/rig/rotate `revolutions`: refused values change nothing; 5 turns store 5 turns.
  add_test(NAME server_rotation_revolutions_test
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_rotation_revolutions.py
            --server $<TARGET_FILE:bc-server> --repo ${PROJECT_SOURCE_DIR})
  set_tests_properties(server_rotation_revolutions_test PROPERTIES LABELS integration TIMEOUT 120)
endif()
if(TARGET bc-server)
  # The database's disk fills up while a lift-up records: rotor stays up, health degraded, causes named.
  # Mounts a 24 MiB tmpfs (root); skipped with a message where it cannot.
  add_test(NAME server_storage_full_test
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_storage_full.py
            --server $<TARGET_FILE:bc-server> --repo ${PROJECT_SOURCE_DIR})
  set_tests_properties(server_storage_full_test PROPERTIES LABELS integration TIMEOUT 120 SKIP_RETURN_CODE 77)
endif()
