bc_add_library(rt_telemetry SOURCES sample.cpp pretrigger_recorder.cpp)
