bc_add_gtest(test_rt_telemetry SOURCES test_telemetry.cpp DEPS rt_telemetry Threads::Threads LABELS unit)
