// CSV export as a pull cursor over the stored chunks (db/csv_export.hpp), and the ostream form.
#include "db/csv_export.hpp"

#include "db/sample_codec.hpp"
#include "db/store_impl.hpp"
#include "db/validate.hpp"

#include <algorithm>
#include <charconv>
#include <ostream>

namespace db {
namespace {

void append_number(std::string& s, auto value) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), value);
  s.append(buf, r.ptr);
}

}  // namespace

CsvExport::CsvExport(const Store& store, std::int64_t run_id, const std::vector<std::string>& channels)
    : store_(store), run_id_(run_id) {
  RunRecord run;
  {
    auto lease = store_.impl_->reads->acquire();
    run = detail::load_run(*lease, run_id);
  }
  if (channels.empty()) {
    for (std::size_t i = 0; i < run.channels.size(); ++i) columns_.push_back(i);
  } else {
    for (const auto& n : channels) {
      auto it = std::find_if(run.channels.begin(), run.channels.end(),
                             [&](const ChannelSpec& c) { return c.name == n; });
      if (it == run.channels.end()) {
        throw InvalidArgument("channel " + validate::quote(n) + " is not a channel of run " +
                              std::to_string(run_id));
      }
      columns_.push_back(static_cast<std::size_t>(it - run.channels.begin()));
    }
  }
  if (run.samples != "full") throw Conflict(detail::no_full_rate_samples(run));
  stored_channels_ = run.channels.size();
  if (run.status != "running") expected_rows_ = run.sample_count;
  period_ns_ = run.sample_rate_hz > 0 ? 1e9 / run.sample_rate_hz : 0.0;
  header_ = "sample,t_ns";
  for (std::size_t c : columns_) {
    header_ += ',';
    header_ += run.channels[c].name;
    if (!run.channels[c].unit.empty()) header_ += " [" + run.channels[c].unit + "]";
  }
  header_ += '\n';
}

bool CsvExport::next(std::string& out) {
  out.clear();
  if (!header_sent_) {
    header_sent_ = true;
    out = header_;
    return true;
  }
  if (done_) return false;
  std::int64_t first = 0, count = 0, t0 = 0;
  {
    auto lease = store_.impl_->reads->acquire();
    auto st = lease->prepare(
        "SELECT first_sample, sample_count, t0_ns, data FROM sample_chunks "
        "WHERE run_id = ? AND first_sample >= ? ORDER BY first_sample LIMIT 1");
    st->bind(1, run_id_);
    st->bind(2, next_first_sample_);
    if (!st->step()) {
      done_ = true;
      // An ended run's samples only go away by Store::delete_samples: one that ran meanwhile must
      // not leave a silently short file (the caller truncates the response visibly).
      if (expected_rows_ && rows_ < *expected_rows_)
        throw StorageError("the samples of run " + std::to_string(run_id_) +
                           " were removed during the export (evicted to stay within the storage budget, or "
                           "deleted; " + std::to_string(rows_) + " of " + std::to_string(*expected_rows_) +
                           " rows sent)");
      return false;
    }
    first = st->column_int(0);
    count = st->column_int(1);
    t0 = st->column_int(2);
    if (count <= 0) {
      throw StorageError("chunk at sample " + std::to_string(first) + " of run " + std::to_string(run_id_) +
                         " has no samples");
    }
    detail::decode_chunk(st->column_blob(3), stored_channels_, static_cast<std::size_t>(count), data_);
  }
  const auto n = static_cast<std::size_t>(count);
  out.reserve(n * (24 + 14 * columns_.size()));
  for (std::size_t k = 0; k < n; ++k) {
    append_number(out, first + static_cast<std::int64_t>(k));
    out += ',';
    append_number(out, codec::sample_time_ns(t0, static_cast<std::int64_t>(k), period_ns_));
    for (std::size_t c : columns_) {
      out += ',';
      append_number(out, data_[c * n + k]);
    }
    out += '\n';
  }
  next_first_sample_ = first + count;
  rows_ += count;
  return true;
}

std::int64_t Store::export_csv(std::int64_t run_id, std::ostream& out,
                               const std::vector<std::string>& channels) const {
  CsvExport cursor(*this, run_id, channels);
  std::string piece;
  while (cursor.next(piece)) {
    out.write(piece.data(), static_cast<std::streamsize>(piece.size()));
    if (!out) throw StorageError("CSV export of run " + std::to_string(run_id) + ": write failed");
  }
  out.flush();
  return cursor.rows_written();
}

}  // namespace db
