#pragma once
/// @file
/// A run's samples as CSV, produced one stored chunk at a time (pull cursor), so a caller can send
/// an arbitrarily long run with memory bounded by one chunk's text (≈ 2000 rows).
///
/// Text: header `sample,t_ns,<name> [<unit>],...`, then one row per sample
/// `<index>,<t0_ns + llround(k·1e9/rate)>,<v_0>,...`, floats in shortest round-trip form
/// (std::to_chars: parsing a value back gives the stored float32 bit for bit).
///
/// Each next() borrows a read connection only for the one chunk it reads (no long-held
/// snapshot: a slow reader neither blocks the read pool nor stops WAL checkpoints). Chunks are
/// append-only and never change once stored, so the rows of a finished run are exactly its stored
/// samples (unless Store::delete_samples removes them meanwhile: then next() throws); on a run still
/// recording, the export ends at the chunks stored when it reaches them.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace db {

class Store;

class CsvExport {
 public:
  /// Checks the run and the channel names (empty: all, in stored order). Throws db::NotFound
  /// (unknown run) or db::InvalidArgument naming a channel the run does not have.
  CsvExport(const Store& store, std::int64_t run_id, const std::vector<std::string>& channels = {});

  /// Replaces `out` with the next piece of text: first the header line, then one stored chunk's
  /// rows per call. Returns false (and leaves `out` empty) when the export is complete.
  /// Throws db::StorageError if a chunk cannot be read or is inconsistent.
  bool next(std::string& out);

  std::int64_t rows_written() const { return rows_; }
  std::int64_t run_id() const { return run_id_; }

 private:
  const Store& store_;
  std::int64_t run_id_;
  std::string header_;
  std::vector<std::size_t> columns_;  ///< channel indexes to write, in order
  std::optional<std::int64_t> expected_rows_;  ///< an ended run's sample count when the export began
  std::size_t stored_channels_ = 0;
  double period_ns_ = 0.0;
  bool header_sent_ = false;
  bool done_ = false;
  std::int64_t next_first_sample_ = 0;
  std::int64_t rows_ = 0;
  std::vector<float> data_;  ///< reused decode buffer (one chunk)
};

}  // namespace db
