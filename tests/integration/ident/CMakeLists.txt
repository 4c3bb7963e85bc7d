# Step VI on the twin in virtual time: the stepped sine and the multisine on truths offset from every
# prior, on three twins and on nonlinear ones.
bc_add_area_gtest(SOURCES test_identify_twin.cpp test_identify_twin_multisine.cpp
  DEPS rt_ident rt_bus_sim rt_twin rt_loop rt_design cfg)
