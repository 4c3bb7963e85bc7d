bc_add_area_gtest(SOURCES test_flexible_model.cpp test_closed_loop_identification.cpp test_retune_gain_set.cpp
  test_mat_export.cpp
  DEPS rt_ident rt_control rt_ident_export)
