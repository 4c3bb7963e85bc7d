# rt/bus/ethercat: codec, emulated slaves, CiA 402, master, bus, links. The JSON loader of the
# segment is config's (tests/unit/config/test_ethercat_config.cpp).
bc_add_area_gtest(
  SOURCES test_frame_codec.cpp test_frame_fuzz.cpp test_emulated_esc.cpp test_cia402.cpp test_master.cpp
          test_ethercat_bus.cpp test_allocation.cpp test_config_validation.cpp test_raw_link.cpp test_keep_alive.cpp
  DEPS test_allocation_counter test_ethercat_machine_config rt_bus_ethercat)
