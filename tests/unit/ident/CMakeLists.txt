bc_add_gtest(test_ident SOURCES test_flexible_model.cpp test_closed_loop_identification.cpp DEPS rt_ident rt_control LABELS unit)
bc_add_gtest(test_ident_export SOURCES test_mat_export.cpp DEPS rt_ident_export LABELS unit)
