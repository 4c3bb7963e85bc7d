# Master and virtual rig as two processes over a veth pair in a private network namespace.
if(TARGET ecat-virtual-rig AND TARGET ecat-master-probe)
  bc_add_gtest(ethercat_veth_tests SOURCES veth_test.cpp DEPS nlohmann_json::nlohmann_json LABELS integration)
  add_dependencies(ethercat_veth_tests ecat-virtual-rig ecat-master-probe)
  get_filename_component(ECAT_REPO_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)
  target_compile_definitions(ethercat_veth_tests PRIVATE
    ECAT_RIG_BIN="$<TARGET_FILE:ecat-virtual-rig>"
    ECAT_PROBE_BIN="$<TARGET_FILE:ecat-master-probe>"
    ECAT_CONFIG_FILE="${ECAT_REPO_ROOT}/config/ethercat.json"
    ECAT_HAVE_TWIN=$<IF:$<TARGET_EXISTS:rt_bus_sim>,1,0>)
endif()
