// Sample chunks: validated append through the writer queue, range reads with min/max decimation.
#include "db/sample_codec.hpp"
#include "db/store_impl.hpp"
#include "db/validate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace db {

void validate_block(const char* what, std::int64_t count, std::size_t channels,
                    const std::vector<float>& data) {
  if (count < 1 || count > kMaxChunkSamples) {
    throw InvalidArgument(std::string(what) + " count " + std::to_string(count) +
                          " is out of range 1.." + std::to_string(kMaxChunkSamples));
  }
  if (channels == 0) {
    throw InvalidArgument(std::string(what) + ": the run declares no channels");
  }
  const std::size_t expected = static_cast<std::size_t>(count) * channels;
  if (data.size() != expected) {
    throw InvalidArgument(std::string(what) + " data has " + std::to_string(data.size()) +
                          " values; expected count * channels = " + std::to_string(count) +
                          " * " + std::to_string(channels) + " = " + std::to_string(expected));
  }
  const std::size_t bad = codec::first_non_finite(data);
  if (bad != data.size()) {
    throw InvalidArgument(std::string(what) + " data is not finite at channel " +
                          std::to_string(bad / static_cast<std::size_t>(count)) + " sample " +
                          std::to_string(bad % static_cast<std::size_t>(count)));
  }
}

namespace detail {

void insert_chunk(sql::Connection& c, std::int64_t run_id, const ChunkInput& chunk,
                  double sample_rate_hz, const std::vector<float>& min_max) {
  const double period_ns = 1e9 / sample_rate_hz;
  auto st = c.prepare(
      "INSERT INTO sample_chunks(run_id, first_sample, sample_count, t0_ns, t_end_ns, minmax, "
      "data) VALUES (?, ?, ?, ?, ?, ?, ?)");
  st->bind(1, run_id);
  st->bind(2, chunk.first_sample);
  st->bind(3, chunk.count);
  st->bind(4, chunk.t0_ns);
  st->bind(5, codec::sample_time_ns(chunk.t0_ns, chunk.count - 1, period_ns));
  st->bind_blob(6, codec::as_bytes(min_max));
  st->bind_blob(7, codec::as_bytes(chunk.data));
  st->exec();
}

}  // namespace detail

bool Store::enqueue_chunk(std::int64_t run_id, ChunkInput chunk, bool block) {
  // Validation happens here, in the caller's thread, so a bad chunk is refused synchronously
  // with a clear error and never reaches the queue.
  std::unique_lock lock(impl_->open_runs_mutex);
  auto it = impl_->open_runs.find(run_id);
  if (it == impl_->open_runs.end()) {
    lock.unlock();
    const RunRecord r = get_run(run_id);  // throws NotFound
    throw Conflict("run " + std::to_string(run_id) + " is not recording (status " + r.status +
                   (r.status == "running" ? ", begun by another process" : "") + ")");
  }
  OpenRun& open = it->second;
  validate_block("chunk", chunk.count, open.channel_count, chunk.data);
  if (chunk.first_sample < open.next_first_sample) {
    throw InvalidArgument("chunk first_sample " + std::to_string(chunk.first_sample) +
                          " overlaps stored samples; the next free index is " +
                          std::to_string(open.next_first_sample));
  }
  if (chunk.t0_ns <= open.last_t_end_ns) {
    throw InvalidArgument("chunk t0_ns " + std::to_string(chunk.t0_ns) +
                          " is not after the previous chunk's last sample at " +
                          std::to_string(open.last_t_end_ns));
  }
  const double rate = open.sample_rate_hz;
  const std::int64_t t_end =
      codec::sample_time_ns(chunk.t0_ns, chunk.count - 1, 1e9 / rate);
  auto min_max = std::make_shared<std::vector<float>>(
      codec::min_max(chunk.data, open.channel_count, static_cast<std::size_t>(chunk.count)));
  const std::size_t bytes = chunk.data.size() * sizeof(float);
  auto payload = std::make_shared<ChunkInput>(std::move(chunk));

  Writer::Task task;
  task.is_chunk = true;
  task.bytes = bytes;
  task.run = [run_id, payload, min_max, rate](sql::Connection& c) {
    detail::insert_chunk(c, run_id, *payload, rate, *min_max);
  };
  Writer* writer = impl_->writer.get();
  task.on_fail = [writer, run_id, first = payload->first_sample](std::exception_ptr e) {
    std::string what = "chunk of run " + std::to_string(run_id) + " at sample " +
                       std::to_string(first) + " was not stored: ";
    try {
      std::rethrow_exception(e);
    } catch (const std::exception& ex) {
      what += ex.what();
    }
    writer->record_async_failure(what);
  };
  const std::int64_t next_first = payload->first_sample + payload->count;
  // Holding the lock while pushing keeps per-run order identical to queue order; the writer
  // never takes this lock, so blocking here cannot deadlock it.
  if (!impl_->writer->push(std::move(task), block)) return false;
  open.next_first_sample = next_first;
  open.last_t_end_ns = t_end;
  return true;
}

void Store::append_chunk(std::int64_t run_id, ChunkInput chunk) {
  enqueue_chunk(run_id, std::move(chunk), /*block=*/true);
}

bool Store::try_append_chunk(std::int64_t run_id, ChunkInput chunk) {
  return enqueue_chunk(run_id, std::move(chunk), /*block=*/false);
}

namespace {

struct ChunkMeta {
  std::int64_t rowid{};
  std::int64_t first_sample{};
  std::int64_t count{};
  std::int64_t t0_ns{};
  std::vector<float> min_max;
  std::int64_t k0{};  // samples [k0, k1) of this chunk fall in the range
  std::int64_t k1{};
};

// First k in [0, count] with time(k) >= t (time is monotonic in k).
std::int64_t first_at_or_after(std::int64_t t0, std::int64_t count, double period, std::int64_t t) {
  if (t <= t0) return 0;
  auto k = static_cast<std::int64_t>(std::ceil(static_cast<double>(t - t0) / period));
  k = std::clamp<std::int64_t>(k, 0, count);
  while (k > 0 && codec::sample_time_ns(t0, k - 1, period) >= t) --k;
  while (k < count && codec::sample_time_ns(t0, k, period) < t) ++k;
  return k;
}

std::vector<std::size_t> resolve_channels(const RunRecord& run,
                                          const std::vector<std::string>& names) {
  std::vector<std::size_t> idx;
  if (names.empty()) {
    for (std::size_t i = 0; i < run.channels.size(); ++i) idx.push_back(i);
    return idx;
  }
  for (const auto& n : names) {
    auto it = std::find_if(run.channels.begin(), run.channels.end(),
                           [&](const ChannelSpec& c) { return c.name == n; });
    if (it == run.channels.end()) {
      std::string list;
      for (const auto& c : run.channels) list += (list.empty() ? "" : ", ") + c.name;
      throw InvalidArgument("channel " + validate::quote(n) + " is not a channel of run " +
                            std::to_string(run.id) + " (channels: " + list + ")");
    }
    idx.push_back(static_cast<std::size_t>(it - run.channels.begin()));
  }
  return idx;
}

// Reads samples [k0, k1) of one channel of a chunk straight from the BLOB.
void read_channel(sql::BlobReader& blob, const ChunkMeta& m, std::size_t channel,
                  std::size_t channel_count, std::vector<float>& out) {
  const auto n = static_cast<std::size_t>(m.k1 - m.k0);
  out.resize(n);
  if (blob.size() != static_cast<std::size_t>(m.count) * channel_count * sizeof(float)) {
    throw StorageError("chunk at sample " + std::to_string(m.first_sample) + " has " +
                       std::to_string(blob.size()) + " bytes; the run's channels need " +
                       std::to_string(static_cast<std::size_t>(m.count) * channel_count * 4));
  }
  const std::size_t offset =
      (channel * static_cast<std::size_t>(m.count) + static_cast<std::size_t>(m.k0)) *
      sizeof(float);
  blob.read(std::as_writable_bytes(std::span<float>(out)), offset);
}

}  // namespace

SampleSeries Store::read_samples(std::int64_t run_id, const SampleQuery& q) const {
  if (q.max_points < 2 || q.max_points > kMaxPoints) {
    throw InvalidArgument("max_points " + std::to_string(q.max_points) + " is out of range 2.." +
                          std::to_string(kMaxPoints));
  }
  if (q.from_ns && q.to_ns && *q.from_ns > *q.to_ns) {
    throw InvalidArgument("from " + std::to_string(*q.from_ns) + " is after to " +
                          std::to_string(*q.to_ns));
  }
  auto lease = impl_->reads->acquire();
  ReadSnapshot snapshot(*lease);
  const RunRecord run = detail::load_run(*lease, run_id);
  const std::vector<std::size_t> chans = resolve_channels(run, q.channels);

  SampleSeries out;
  for (std::size_t c : chans) out.channels.push_back(run.channels[c]);
  out.sample_rate_hz = run.sample_rate_hz;
  if (run.chunk_count == 0 || chans.empty()) {
    out.from_ns = q.from_ns.value_or(run.started_ns);
    out.to_ns = q.to_ns.value_or(out.from_ns);
    out.values.resize(chans.size());
    return out;
  }
  // Extent of the data, from the two indexes (O(log n), no row reads).
  std::int64_t data_begin = 0;
  std::int64_t data_end = 0;
  if (!q.from_ns) {
    auto st = lease->prepare(
        "SELECT t0_ns FROM sample_chunks WHERE run_id = ? ORDER BY first_sample LIMIT 1");
    st->bind(1, run_id);
    if (st->step()) data_begin = st->column_int(0);
  }
  if (!q.to_ns) {
    auto st = lease->prepare("SELECT MAX(t_end_ns) FROM sample_chunks WHERE run_id = ?");
    st->bind(1, run_id);
    if (st->step()) data_end = st->column_int(0);
  }
  const std::int64_t from = q.from_ns.value_or(data_begin);
  const std::int64_t to = q.to_ns.value_or(data_end);
  out.from_ns = from;
  out.to_ns = to;
  if (from > to) {
    throw InvalidArgument("from " + std::to_string(from) + " is after to " + std::to_string(to));
  }
  const double period = 1e9 / run.sample_rate_hz;

  // Pass 1: metadata of the chunks overlapping [from, to] (no BLOB data touched).
  std::vector<ChunkMeta> metas;
  {
    auto st = lease->prepare(
        "SELECT id, first_sample, sample_count, t0_ns, minmax FROM sample_chunks "
        "WHERE run_id = ? AND t_end_ns >= ? ORDER BY t_end_ns");
    st->bind(1, run_id);
    st->bind(2, from);
    while (st->step()) {
      ChunkMeta m;
      m.rowid = st->column_int(0);
      m.first_sample = st->column_int(1);
      m.count = st->column_int(2);
      m.t0_ns = st->column_int(3);
      if (m.t0_ns > to) break;  // chunks are in time order: nothing later overlaps
      const auto mm = st->column_blob(4);
      m.min_max.resize(mm.size() / sizeof(float));
      codec::decode(mm, m.min_max);
      m.k0 = first_at_or_after(m.t0_ns, m.count, period, from);
      m.k1 = to == INT64_MAX ? m.count : first_at_or_after(m.t0_ns, m.count, period, to + 1);
      if (m.k1 > m.k0) {
        out.samples_in_range += m.k1 - m.k0;
        metas.push_back(std::move(m));
      }
    }
  }

  sql::BlobReader blob(*lease, "sample_chunks", "data");
  std::vector<float> buffer;  // one channel's samples of one chunk
  const std::size_t nch = run.channels.size();
  if (out.samples_in_range <= q.max_points) {
    out.values.assign(chans.size(), {});
    for (auto& v : out.values) v.reserve(static_cast<std::size_t>(out.samples_in_range));
    out.t_ns.reserve(static_cast<std::size_t>(out.samples_in_range));
    for (const ChunkMeta& m : metas) {
      for (std::int64_t k = m.k0; k < m.k1; ++k) {
        out.t_ns.push_back(codec::sample_time_ns(m.t0_ns, k, period));
      }
      blob.open(m.rowid);
      for (std::size_t i = 0; i < chans.size(); ++i) {
        read_channel(blob, m, chans[i], nch, buffer);
        out.values[i].insert(out.values[i].end(), buffer.begin(), buffer.end());
      }
    }
    return out;
  }

  // Decimation: max_points/2 equal time buckets over [from, to], min and max per bucket.
  // Bucket b holds the samples with from + b*w <= t < from + (b+1)*w, w = ceil((to-from+1)/B).
  out.decimated = true;
  const std::int64_t buckets = q.max_points / 2;
  const auto span = static_cast<std::uint64_t>(to) - static_cast<std::uint64_t>(from) + 1u;
  const auto width = std::max<std::uint64_t>(
      1u, span / static_cast<std::uint64_t>(buckets) +
              (span % static_cast<std::uint64_t>(buckets) != 0 ? 1u : 0u));
  out.bucket_ns = static_cast<std::int64_t>(width);
  const auto bucket_of = [&](std::int64_t t) {
    // Unsigned difference: exact for any from <= t.
    const std::uint64_t b = (static_cast<std::uint64_t>(t) - static_cast<std::uint64_t>(from)) / width;
    return static_cast<std::int64_t>(std::min<std::uint64_t>(b, static_cast<std::uint64_t>(buckets - 1)));
  };
  // Start time of bucket b, saturating at INT64_MAX.
  const auto bucket_start = [&](std::int64_t b) {
    const std::uint64_t offset = static_cast<std::uint64_t>(b) * width;
    const std::uint64_t room =
        static_cast<std::uint64_t>(INT64_MAX) - static_cast<std::uint64_t>(from);
    return offset > room ? INT64_MAX : static_cast<std::int64_t>(static_cast<std::uint64_t>(from) + offset);
  };
  const auto nb = static_cast<std::size_t>(buckets);
  std::vector<std::int64_t> counts(nb, 0);
  std::vector<std::vector<float>> lo(chans.size(),
                                     std::vector<float>(nb, std::numeric_limits<float>::max()));
  std::vector<std::vector<float>> hi(chans.size(),
                                     std::vector<float>(nb, std::numeric_limits<float>::lowest()));
  std::vector<std::vector<float>> block(chans.size());
  for (const ChunkMeta& m : metas) {
    const std::int64_t b0 = bucket_of(codec::sample_time_ns(m.t0_ns, m.k0, period));
    const std::int64_t b1 = bucket_of(codec::sample_time_ns(m.t0_ns, m.k1 - 1, period));
    if (b0 == b1 && m.k0 == 0 && m.k1 == m.count) {
      // Whole chunk in one bucket: its stored min/max answer without reading the samples.
      const auto b = static_cast<std::size_t>(b0);
      counts[b] += m.count;
      for (std::size_t i = 0; i < chans.size(); ++i) {
        lo[i][b] = std::min(lo[i][b], m.min_max[2 * chans[i]]);
        hi[i][b] = std::max(hi[i][b], m.min_max[2 * chans[i] + 1]);
      }
      continue;
    }
    blob.open(m.rowid);
    for (std::size_t i = 0; i < chans.size(); ++i) read_channel(blob, m, chans[i], nch, block[i]);
    // Walk the buckets this chunk touches; each is a contiguous run of samples.
    std::int64_t k = m.k0;
    for (std::int64_t b = b0; b <= b1 && k < m.k1; ++b) {
      const std::int64_t k_end =
          b == b1 ? m.k1
                  : std::min(m.k1, first_at_or_after(m.t0_ns, m.count, period, bucket_start(b + 1)));
      if (k_end <= k) continue;
      const auto bi = static_cast<std::size_t>(b);
      counts[bi] += k_end - k;
      for (std::size_t i = 0; i < chans.size(); ++i) {
        const auto first = block[i].begin() + (k - m.k0);
        const auto last = block[i].begin() + (k_end - m.k0);
        const auto [mn, mx] = std::minmax_element(first, last);
        lo[i][bi] = std::min(lo[i][bi], *mn);
        hi[i][bi] = std::max(hi[i][bi], *mx);
      }
      k = k_end;
    }
  }
  out.min.assign(chans.size(), {});
  out.max.assign(chans.size(), {});
  for (std::size_t b = 0; b < nb; ++b) {
    if (counts[b] == 0) continue;  // a gap in the recording stays a gap
    out.t_ns.push_back(bucket_start(static_cast<std::int64_t>(b)));
    out.bucket_count.push_back(counts[b]);
    for (std::size_t i = 0; i < chans.size(); ++i) {
      out.min[i].push_back(lo[i][b]);
      out.max[i].push_back(hi[i][b]);
    }
  }
  return out;
}

std::vector<ChunkRecord> Store::read_chunks(std::int64_t run_id, std::int64_t first_sample,
                                            std::int64_t count) const {
  if (first_sample < 0 || count < 0) {
    throw InvalidArgument("first_sample " + std::to_string(first_sample) + " and count " +
                          std::to_string(count) + " must be >= 0");
  }
  const std::int64_t end =
      count > INT64_MAX - first_sample ? INT64_MAX : first_sample + count;
  auto lease = impl_->reads->acquire();
  ReadSnapshot snapshot(*lease);
  const RunRecord run = detail::load_run(*lease, run_id);
  const std::size_t nch = run.channels.size();
  std::vector<ChunkRecord> out;
  auto st = lease->prepare(
      "SELECT first_sample, sample_count, t0_ns, minmax, data FROM sample_chunks "
      "WHERE run_id = ?1 AND first_sample < ?2 AND first_sample + sample_count > ?3 "
      "ORDER BY first_sample");
  st->bind(1, run_id);
  st->bind(2, end);
  st->bind(3, first_sample);
  while (st->step()) {
    ChunkRecord r;
    r.first_sample = st->column_int(0);
    r.count = st->column_int(1);
    r.t0_ns = st->column_int(2);
    const auto mm = st->column_blob(3);
    std::vector<float> pairs(mm.size() / sizeof(float));
    codec::decode(mm, pairs);
    for (std::size_t c = 0; c + 1 < pairs.size(); c += 2) {
      r.min.push_back(pairs[c]);
      r.max.push_back(pairs[c + 1]);
    }
    const auto data = st->column_blob(4);
    if (data.size() != static_cast<std::size_t>(r.count) * nch * sizeof(float)) {
      throw StorageError("chunk at sample " + std::to_string(r.first_sample) + " of run " +
                         std::to_string(run_id) + " has " + std::to_string(data.size()) +
                         " bytes, expected " +
                         std::to_string(static_cast<std::size_t>(r.count) * nch * 4));
    }
    r.data.resize(data.size() / sizeof(float));
    codec::decode(data, r.data);
    out.push_back(std::move(r));
  }
  return out;
}

std::int64_t Store::delete_samples(std::int64_t run_id, const std::string& actor) {
  validate::text("actor", actor, 256, /*allow_empty=*/false);
  return impl_->writer->call([&](sql::Connection& c) {
    const RunRecord run = detail::load_run(c, run_id);
    if (run.status == "running")
      throw Conflict("run " + std::to_string(run_id) + " is still running: its samples are being recorded");
    auto del = c.prepare("DELETE FROM sample_chunks WHERE run_id = ?");
    del->bind(1, run_id);
    del->exec();
    // The totals trigger counts inserts only: the deleted chunks leave the totals here.
    const nlohmann::json note = {{"samples_deleted",
                                  {{"samples", run.sample_count}, {"chunks", run.chunk_count},
                                   {"time_ns", now_ns()}, {"by", actor}}}};
    auto upd = c.prepare(
        "UPDATE runs SET sample_count = 0, chunk_count = 0, metrics_json = json_patch(metrics_json, ?) WHERE id = ?");
    const std::string text = note.dump();
    upd->bind(1, std::string_view(text));
    upd->bind(2, run_id);
    upd->exec();
    return run.sample_count;
  });
}

}  // namespace db
