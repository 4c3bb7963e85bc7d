bc_add_area_gtest(SOURCES test_crash_recovery.cpp DEPS bc_db)
