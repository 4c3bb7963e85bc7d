# Code shared by test binaries. The allocation counter is an OBJECT library so its operator new
# replacement is always linked in (a static archive member would be dropped if nothing named it).
add_library(test_allocation_counter OBJECT allocation_counter.cpp)
target_link_libraries(test_allocation_counter PRIVATE bc_project_options)
