# Unit tests of the server's Beast-free parts (router, JSON bodies, problems, auth + control lease,
# frame codec, stream hub fan-out and backpressure, static files). In the sanitizer build server/ is
# not configured, so the same sources are compiled here.
if(TARGET bc_server_api)
  set(server_unit_deps bc_server_api)
else()
  bc_add_library(bc_server_unit_core SOURCES
    ${PROJECT_SOURCE_DIR}/server/http/api_types.cpp ${PROJECT_SOURCE_DIR}/server/http/problem.cpp
    ${PROJECT_SOURCE_DIR}/server/http/router.cpp ${PROJECT_SOURCE_DIR}/server/http/json_body.cpp
    ${PROJECT_SOURCE_DIR}/server/http/static_files.cpp ${PROJECT_SOURCE_DIR}/server/http/websocket_handshake.cpp
    ${PROJECT_SOURCE_DIR}/server/auth/token_hash.cpp
    ${PROJECT_SOURCE_DIR}/server/auth/authenticator.cpp ${PROJECT_SOURCE_DIR}/server/stream/frame_codec.cpp
    ${PROJECT_SOURCE_DIR}/server/stream/stream_hub.cpp ${PROJECT_SOURCE_DIR}/server/jobs/job_pool.cpp
    ${PROJECT_SOURCE_DIR}/server/app/liftup_requirements.cpp
    DEPS rt_telemetry rt_loop OpenSSL::Crypto nlohmann_json::nlohmann_json Threads::Threads)
  set(server_unit_deps bc_server_unit_core)
endif()
bc_add_area_gtest(SOURCES test_server_components.cpp DEPS ${server_unit_deps})
# Identification pieces of the server (plan parsing, time-left estimator, indirect FRF estimate).
if(TARGET bc_server_api)
  bc_add_area_gtest(VARIANT identification SOURCES test_identification.cpp DEPS bc_server_api)
else()
  bc_add_area_gtest(VARIANT identification SOURCES test_identification.cpp
    ${PROJECT_SOURCE_DIR}/server/app/identification_eta.cpp ${PROJECT_SOURCE_DIR}/server/app/identification_plan.cpp
    ${PROJECT_SOURCE_DIR}/server/app/identification_results.cpp ${PROJECT_SOURCE_DIR}/server/api/identification_request.cpp
    DEPS bc_server_unit_core rt_ident rt_excite)
endif()
# The one error → problem mapping (server/api/problems.cpp). Needs the api library (not in the
# sanitizer build).
if(TARGET bc_server_api)
  bc_add_area_gtest(VARIANT problems SOURCES test_problems.cpp DEPS bc_server_api)
endif()
# Rotation runs (rotation_run.*): turns, samples and 1× amplitude against closed forms,
# dropped samples, the recording timeout. Needs the server library (not in the sanitizer build).
if(TARGET bc_server_app)
  bc_add_area_gtest(VARIANT rotation SOURCES test_rotation_run.cpp DEPS bc_server_app)
endif()
# The lift-up recorder (recorder.*, run_recording.*): runs cut at their command's and end event's
# cycles against a real store, with the pump's backlog before and after. Needs the server library.
if(TARGET bc_server_app)
  bc_add_area_gtest(VARIANT recorder SOURCES test_recorder.cpp DEPS bc_server_app)
endif()
# /samples written piece by piece (samples_json_body.*): parses to the series, raw and decimated.
if(TARGET bc_server_api)
  bc_add_area_gtest(VARIANT samples_body SOURCES test_samples_json_body.cpp DEPS bc_server_api)
endif()
# Storage budget and floor from server.json and the disk (server/app/storage_limits.*).
if(TARGET bc_server_app)
  bc_add_area_gtest(VARIANT storage SOURCES test_storage_limits.cpp DEPS bc_server_app)
endif()
# The store's storage events on the stream (storage_events.*), against a real store.
if(TARGET bc_server_app)
  bc_add_area_gtest(VARIANT storage_events SOURCES test_storage_events.cpp DEPS bc_server_app)
endif()
