# The realtime side: depends on Eigen (and the OS for bus and clocks) only; knows nothing of the server.
bc_add_library(rt_bus SOURCES bus/process_image.cpp DEPS Eigen3::Eigen)
foreach(sub telemetry model design control twin bus/sim bus/design_model bus/ethercat excite loop ident)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
