bc_add_gtest(test_db
  SOURCES test_schema.cpp test_models_gain_sets.cpp test_runs_samples.cpp
          test_events_tokens.cpp test_writer.cpp test_chunk_codec.cpp test_retention.cpp
          test_migration.cpp
  DEPS bc_db SQLite::SQLite3
  LABELS unit)
target_compile_definitions(test_db PRIVATE BC_DB_FIXTURE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
target_include_directories(test_db PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
