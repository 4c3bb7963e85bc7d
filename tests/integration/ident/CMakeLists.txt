bc_add_gtest(test_ident_twin SOURCES test_identify_twin.cpp
  DEPS rt_ident rt_bus_sim rt_twin rt_loop rt_design LABELS integration)
