# Code shared by more than one test folder. The allocation counter is an OBJECT library so its
# operator new replacement is always linked in (a static archive member would be dropped if nothing
# named it).
add_library(test_allocation_counter OBJECT allocation_counter.cpp)
target_link_libraries(test_allocation_counter PRIVATE bc_project_options)

# The segment of config/ethercat.json built in code (unit, integration and bench of rt/bus/ethercat).
if(TARGET rt_bus_ethercat)
  add_library(test_ethercat_machine_config STATIC ethercat_machine_config.cpp)
  target_link_libraries(test_ethercat_machine_config PUBLIC bc_project_options rt_bus_ethercat)
endif()
