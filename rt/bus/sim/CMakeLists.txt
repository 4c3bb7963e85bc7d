# SimBus: rt::bus::Bus over the digital twin (virtual or wall-clock stepping).
bc_add_library(rt_bus_sim SOURCES sim_bus.cpp DEPS rt_twin rt_bus)
