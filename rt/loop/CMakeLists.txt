bc_add_library(rt_loop SOURCES cycle_clock.cpp rig_loop.cpp rig_runtime.cpp liftup.cpp
  DEPS rt_control rt_telemetry rt_bus Threads::Threads)
