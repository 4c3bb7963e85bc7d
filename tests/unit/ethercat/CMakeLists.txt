bc_add_gtest(ethercat_unit_tests
  SOURCES frame_codec_test.cpp frame_fuzz_test.cpp emulated_esc_test.cpp cia402_test.cpp master_test.cpp
          ethercat_bus_test.cpp allocation_test.cpp config_test.cpp test_config.cpp
  DEPS rt_bus_ethercat
  LABELS unit)
