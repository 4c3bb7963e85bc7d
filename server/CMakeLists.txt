# bc-server in three layers (docs/architecture.md). Each is a library that links only the layers
# below it, so the direction cannot turn back:
#   bc_server_transport  http/ auth/ stream/ jobs/ net/: HTTP, auth, streaming, the job pool; knows
#                        nothing of the rig. Beast is included by exactly one translation unit
#                        (net/http_server.cpp) to keep compile time down on two cores.
#   bc_server_app        app/: the domain (rig service, steps I–VI); throws app/errors.hpp, never
#                        HTTP statuses. Links transport for the stream hub and the job pool.
#   bc_server_api        api/: routes, JSON mapping, the one problem mapping (api/problems.cpp).
# The CTest server_layers (cmake/check_server_layers.cmake) fails when a file includes a folder its
# layer may not see; the target links below fail the link when code calls one it may not use.
set(bc_server_rt_deps rt_ident_export rt_ident rt_excite rt_loop rt_bus_ethercat rt_bus_sim rt_bus_design_model rt_control rt_design rt_model rt_telemetry rt_bus)

file(GLOB bc_server_transport_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/http/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/auth/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/stream/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/jobs/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/net/*.cpp)
bc_add_library(bc_server_transport SOURCES ${bc_server_transport_sources}
  DEPS rt_telemetry Boost::headers OpenSSL::Crypto nlohmann_json::nlohmann_json Threads::Threads)

file(GLOB bc_server_app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
bc_add_library(bc_server_app SOURCES ${bc_server_app_sources}
  DEPS bc_server_transport cfg bc_db ${bc_server_rt_deps} OpenSSL::Crypto nlohmann_json::nlohmann_json Threads::Threads)

file(GLOB bc_server_api_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/api/*.cpp)
bc_add_library(bc_server_api SOURCES ${bc_server_api_sources} DEPS bc_server_app bc_server_transport)

add_executable(bc-server main.cpp)
target_link_libraries(bc-server PRIVATE bc_project_options bc_server_api)

# The arrows, checked at configure time on the targets and at test time on the includes.
foreach(lower bc_server_transport bc_server_app)
  get_target_property(links ${lower} LINK_LIBRARIES)
  foreach(upper bc_server_app bc_server_api)
    if(NOT lower STREQUAL upper AND upper IN_LIST links)
      message(FATAL_ERROR "${lower} must not link ${upper} (server layers: docs/architecture.md)")
    endif()
  endforeach()
endforeach()
add_test(NAME server_layers
  COMMAND ${CMAKE_COMMAND} -DSERVER_DIR=${CMAKE_CURRENT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_server_layers.cmake)
set_tests_properties(server_layers PROPERTIES LABELS unit)
