# EtherCAT master, link layer, frame codec and emulated slaves. Depends on the OS only.
bc_add_library(rt_bus_ethercat
  SOURCES config.cpp frame.cpp sii.cpp emulated_esc.cpp cia402.cpp bench_rig.cpp slave_segment.cpp
          in_process_link.cpp raw_socket_link.cpp master.cpp ethercat_bus.cpp ethercat_rig.cpp keep_alive.cpp
  DEPS rt_bus Threads::Threads)
