bc_add_gtest(test_excite SOURCES test_lock_in.cpp test_stepped_sine.cpp allocation_counter.cpp DEPS rt_excite LABELS unit)
