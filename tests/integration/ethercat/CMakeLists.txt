get_filename_component(ECAT_REPO_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)
# Master and virtual rig as two processes over a veth pair in a private network namespace.
if(TARGET ecat-virtual-rig AND TARGET ecat-master-probe)
  bc_add_gtest(ethercat_veth_tests SOURCES veth_test.cpp DEPS nlohmann_json::nlohmann_json LABELS integration)
  add_dependencies(ethercat_veth_tests ecat-virtual-rig ecat-master-probe)
  target_compile_definitions(ethercat_veth_tests PRIVATE
    ECAT_RIG_BIN="$<TARGET_FILE:ecat-virtual-rig>"
    ECAT_PROBE_BIN="$<TARGET_FILE:ecat-master-probe>"
    ECAT_CONFIG_FILE="${ECAT_REPO_ROOT}/config/ethercat.json"
    ECAT_HAVE_TWIN=$<IF:$<TARGET_EXISTS:rt_bus_sim>,1,0>)
endif()

# Step V through the EtherCAT master: the realtime loop lifts the twin's rotor with the twin behind
# the emulated slaves (in-process link, virtual time), compared with the same lift-up on SimBus.
if(TARGET rt_loop AND TARGET rt_bus_sim AND TARGET rt_design AND TARGET rt_bus_design_model)
  bc_add_gtest(ethercat_liftup_tests SOURCES liftup_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../../unit/ethercat/test_config.cpp
    DEPS rt_bus_ethercat rt_loop rt_bus_sim rt_twin rt_bus_design_model rt_design rt_model LABELS integration)
  target_compile_definitions(ethercat_liftup_tests PRIVATE ECAT_CONFIG_FILE="${ECAT_REPO_ROOT}/config/ethercat.json")
endif()

# The server on EtherCAT: bc-server --rig ethercat:<if> lifts the twin behind ecat-virtual-rig over a
# veth pair in the test's own user + network namespace, through REST (fault, trip, recovery, land).
if(TARGET bc-server AND TARGET ecat-virtual-rig)
  bc_add_gtest(ethercat_server_tests SOURCES server_liftup_test.cpp DEPS nlohmann_json::nlohmann_json LABELS integration)
  add_dependencies(ethercat_server_tests bc-server ecat-virtual-rig)
  target_compile_definitions(ethercat_server_tests PRIVATE
    ECAT_RIG_BIN="$<TARGET_FILE:ecat-virtual-rig>"
    BC_SERVER_BIN="$<TARGET_FILE:bc-server>"
    ECAT_REPO_ROOT="${ECAT_REPO_ROOT}")
endif()
