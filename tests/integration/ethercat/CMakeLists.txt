# Master and virtual rig as two processes over a veth pair in a private network namespace.
if(TARGET ecat-virtual-rig AND TARGET ecat-master-probe)
  bc_add_area_gtest(VARIANT veth SOURCES test_veth.cpp DEPS nlohmann_json::nlohmann_json)
  add_dependencies(${BC_TEST_TARGET} ecat-virtual-rig ecat-master-probe)
  target_compile_definitions(${BC_TEST_TARGET} PRIVATE
    ECAT_RIG_BIN="$<TARGET_FILE:ecat-virtual-rig>"
    ECAT_PROBE_BIN="$<TARGET_FILE:ecat-master-probe>"
    ECAT_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ethercat.json"
    ECAT_HAVE_TWIN=$<IF:$<TARGET_EXISTS:rt_bus_sim>,1,0>)
endif()

# The wire format read by Wireshark's EtherCAT dissector (tshark), not by our codec: the master's
# bring-up and 1 s of cycles against ecat-virtual-rig over veth, captured with tcpdump.
if(TARGET ecat-virtual-rig AND TARGET cfg)
  bc_add_area_gtest(VARIANT wire SOURCES test_wire_format.cpp DEPS cfg rt_bus_ethercat nlohmann_json::nlohmann_json)
  add_dependencies(${BC_TEST_TARGET} ecat-virtual-rig)
  target_compile_definitions(${BC_TEST_TARGET} PRIVATE
    ECAT_RIG_BIN="$<TARGET_FILE:ecat-virtual-rig>"
    ECAT_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ethercat.json")
endif()

# Step V through the EtherCAT master: the realtime loop lifts the twin's rotor with the twin behind
# the emulated slaves (in-process link, virtual time), compared with the same lift-up on SimBus.
if(TARGET rt_loop AND TARGET rt_bus_sim AND TARGET rt_design AND TARGET rt_bus_design_model)
  bc_add_area_gtest(VARIANT liftup SOURCES test_liftup.cpp
    DEPS test_ethercat_machine_config rt_bus_ethercat rt_loop rt_bus_sim rt_twin rt_bus_design_model rt_design rt_model)
  target_compile_definitions(${BC_TEST_TARGET} PRIVATE ECAT_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ethercat.json")
endif()

# The server on EtherCAT: bc-server --rig ethercat:<if> lifts the twin behind ecat-virtual-rig over a
# veth pair in the test's own user + network namespace, through REST (fault, trip, recovery, land).
if(TARGET bc-server AND TARGET ecat-virtual-rig)
  bc_add_area_gtest(VARIANT server SOURCES test_server_liftup.cpp DEPS nlohmann_json::nlohmann_json)
  add_dependencies(${BC_TEST_TARGET} bc-server ecat-virtual-rig)
  target_compile_definitions(${BC_TEST_TARGET} PRIVATE
    ECAT_RIG_BIN="$<TARGET_FILE:ecat-virtual-rig>"
    BC_SERVER_BIN="$<TARGET_FILE:bc-server>"
    ECAT_REPO_ROOT="${PROJECT_SOURCE_DIR}")
endif()
