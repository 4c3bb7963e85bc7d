find_package(zstd REQUIRED CONFIG)
bc_add_library(bc_db SOURCES
  sqlite.cpp schema.cpp writer.cpp read_pool.cpp validate.cpp store.cpp store_models.cpp
  store_gain_sets.cpp store_runs.cpp store_samples.cpp store_export.cpp store_capture.cpp
  store_frf.cpp store_events.cpp store_tokens.cpp chunk_codec.cpp sample_summary.cpp
  storage_budget.cpp store_retention.cpp
  DEPS SQLite::SQLite3 Threads::Threads zstd::libzstd_shared)
