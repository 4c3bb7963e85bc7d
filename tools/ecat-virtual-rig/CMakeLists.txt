# ecat-virtual-rig: the machine's slaves (emulated ESCs + a rig behind them) on a network interface.
# ecat-master-probe: bring-up + cyclic exchange over an interface, measuring time to OP and RTT.
# cfg first: its ethercat loader needs rt_bus_ethercat after it on the static link line.
set(ecat_rig_deps cfg rt_bus_ethercat nlohmann_json::nlohmann_json Threads::Threads)
if(TARGET rt_bus_sim)
  list(APPEND ecat_rig_deps rt_bus_sim)
endif()
foreach(tool ecat-virtual-rig ecat-master-probe)
  string(REPLACE "-" "_" src ${tool})
  add_executable(${tool} ${src}.cpp rt_setup.cpp command_line.cpp)
  target_link_libraries(${tool} PRIVATE bc_project_options ${ecat_rig_deps})
  if(TARGET rt_bus_sim)
    target_compile_definitions(${tool} PRIVATE ECAT_HAVE_TWIN=1)
  endif()
endforeach()
target_sources(ecat-virtual-rig PRIVATE fault_commands.cpp)
