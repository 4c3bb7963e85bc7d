bc_add_area_gtest(
  SOURCES test_schema.cpp test_models_gain_sets.cpp test_runs_samples.cpp
          test_events_tokens.cpp test_writer.cpp test_chunk_codec.cpp test_retention.cpp
          test_migration.cpp
  DEPS bc_db SQLite::SQLite3)
target_compile_definitions(${BC_TEST_TARGET} PRIVATE BC_DB_FIXTURE_DIR="${PROJECT_SOURCE_DIR}/tests/support/data/schema_v4")
target_include_directories(${BC_TEST_TARGET} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
