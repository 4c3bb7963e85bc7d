bc_add_area_gtest(SOURCES test_process_image.cpp DEPS rt_bus)
