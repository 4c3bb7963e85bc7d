bc_add_area_gtest(
  SOURCES test_schema.cpp test_models_gain_sets.cpp test_runs_samples.cpp
          test_events_tokens.cpp test_writer.cpp
  DEPS bc_db SQLite::SQLite3)
