bc_add_gtest(test_ident SOURCES test_flexible_model.cpp DEPS rt_ident LABELS unit)
