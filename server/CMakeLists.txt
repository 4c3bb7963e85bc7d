# bc-server: Boost.Beast HTTP/1.1 + WebSocket server. Beast is included by exactly one
# translation unit (net/http_server.cpp) to keep compile time down on the team's two cores.
file(GLOB bc_server_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/http/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/auth/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/stream/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/jobs/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/api/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/net/*.cpp)
set(bc_server_rt_deps rt_ident_export rt_ident rt_excite rt_loop rt_bus_ethercat rt_bus_sim rt_bus_design_model rt_control rt_design rt_model rt_telemetry rt_bus)
bc_add_library(bc_server_core SOURCES ${bc_server_sources}
  DEPS cfg bc_db ${bc_server_rt_deps} Boost::headers OpenSSL::Crypto nlohmann_json::nlohmann_json
       Threads::Threads)

add_executable(bc-server main.cpp)
target_link_libraries(bc-server PRIVATE bc_project_options bc_server_core)
