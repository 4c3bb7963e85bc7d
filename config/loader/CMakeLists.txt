# Library cfg: JSON configuration loaders. Every *.cpp in this folder is part of it, so other
# areas can drop in a loader for their own config file (keep them rt-free of nlohmann: it stays here).
file(GLOB cfg_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
bc_add_library(cfg SOURCES ${cfg_sources} DEPS rt_model rt_design rt_bus_ethercat nlohmann_json::nlohmann_json)
