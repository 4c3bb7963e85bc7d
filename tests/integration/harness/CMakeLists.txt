# The test harness itself: skips turn into failures under BC_REQUIRE_ALL_TESTS=1 (tests/README.md),
# shown on a machine made to refuse namespaces and mounts.
if(NOT TARGET integration_ethercat_veth OR NOT TARGET integration_loop_veth OR NOT TARGET integration_ethercat_server OR NOT TARGET integration_ethercat_wire
   OR NOT TARGET bc-server)
  return()
endif()
find_package(Python3 COMPONENTS Interpreter REQUIRED)
bc_add_script_test(${Python3_EXECUTABLE} test_skips.py ARGS
  --gtest "$<TARGET_FILE:integration_ethercat_veth>:EthercatVeth.*"
  --gtest "$<TARGET_FILE:integration_ethercat_server>:EthercatServer.*"
  --gtest "$<TARGET_FILE:integration_ethercat_wire>:EthercatWireFormat.*"
  --gtest "$<TARGET_FILE:integration_loop_veth>:*"
  --script "${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/integration/server/test_storage_full.py --server $<TARGET_FILE:bc-server> --repo ${PROJECT_SOURCE_DIR}"
  --missing-prerequisite ${PROJECT_SOURCE_DIR}/tests/support/missing_prerequisite.sh)
set_tests_properties(${BC_TEST_NAME} PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
