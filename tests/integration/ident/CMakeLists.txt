bc_add_area_gtest(SOURCES test_identify_twin.cpp DEPS rt_ident rt_bus_sim rt_twin rt_loop rt_design)
