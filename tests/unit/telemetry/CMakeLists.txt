bc_add_area_gtest(SOURCES test_telemetry.cpp DEPS rt_telemetry Threads::Threads)
