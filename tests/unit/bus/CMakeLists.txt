bc_add_gtest(test_process_image SOURCES test_process_image.cpp DEPS rt_bus LABELS unit)
