bc_add_gtest(test_excite SOURCES test_lock_in.cpp test_stepped_sine.cpp DEPS test_allocation_counter rt_excite LABELS unit)
