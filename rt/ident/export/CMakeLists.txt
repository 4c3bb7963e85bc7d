# .mat export of FRF data (libmatio; kept out of rt_ident so the rest of rt stays Eigen-only).
find_library(MATIO_LIBRARY NAMES matio REQUIRED)
find_path(MATIO_INCLUDE_DIR matio.h REQUIRED)
bc_add_library(rt_ident_export SOURCES mat_export.cpp DEPS rt_ident ${MATIO_LIBRARY})
target_include_directories(rt_ident_export SYSTEM PRIVATE ${MATIO_INCLUDE_DIR})
