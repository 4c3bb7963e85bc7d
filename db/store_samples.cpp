// Sample chunks: validated append through the writer queue, range reads with min/max decimation.
#include "db/chunk_codec.hpp"
#include "db/sample_codec.hpp"
#include "db/storage_budget.hpp"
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

void decode_chunk(std::span<const std::byte> data, std::size_t channels, std::size_t count,
                  std::vector<float>& out) {
  out.resize(channels * count);
  if (data.size() == out.size() * sizeof(float)) {
    codec::decode(data, out);
  } else {
    codec::decode_compact(data, channels, count, out);
  }
}

Placement insert_chunk(sql::Connection& c, Store::Impl& impl, std::int64_t run_id,
                  const ChunkInput& chunk, double sample_rate_hz, const std::vector<float>& min_max) {
  const std::size_t channels = min_max.size() / 2;
  const auto count = static_cast<std::size_t>(chunk.count);
  // A chunk BLOB of exactly count x channels x 4 bytes is plain float32; the compact form is used
  // only when it is smaller, so the two can never be confused.
  std::vector<std::byte> compact;
  if (impl.options.compact_chunks) {
    compact = codec::encode_compact(chunk.data, channels, count);
    if (compact.size() >= chunk.data.size() * sizeof(float)) compact.clear();
  }
  const std::span<const std::byte> data =
      compact.empty() ? codec::as_bytes(chunk.data) : std::span<const std::byte>(compact);
  const std::span<const std::byte> mm = codec::as_bytes(min_max);
  const std::int64_t bytes = chunk_storage_bytes(static_cast<std::int64_t>(data.size()),
                                                 static_cast<std::int64_t>(mm.size()), impl.page_size);
  if (!make_room(c, impl, run_id, bytes)) return {false, bytes};
  const double period_ns = 1e9 / sample_rate_hz;
  auto st = c.prepare(
      "INSERT INTO sample_chunks(run_id, first_sample, sample_count, t0_ns, t_end_ns, minmax, "
      "data) VALUES (?, ?, ?, ?, ?, ?, ?)");
  st->bind(1, run_id);
  st->bind(2, chunk.first_sample);
  st->bind(3, chunk.count);
  st->bind(4, chunk.t0_ns);
  st->bind(5, codec::sample_time_ns(chunk.t0_ns, chunk.count - 1, period_ns));
  st->bind_blob(6, mm);
  st->bind_blob(7, data);
  st->exec();
  add_sample_bytes(c, run_id, bytes);
  return {true, bytes};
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
  if (open.stop->stopped.load()) throw StorageFull(open.stop->get());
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
  const std::int64_t next_first = chunk.first_sample + chunk.count;
  if (open.record_mode == "none") {
    open.next_first_sample = next_first;
    open.last_t_end_ns = t_end;
    return true;
  }
  auto min_max = std::make_shared<std::vector<float>>(
      codec::min_max(chunk.data, open.channel_count, static_cast<std::size_t>(chunk.count)));
  const std::size_t bytes = chunk.data.size() * sizeof(float);
  auto payload = std::make_shared<ChunkInput>(std::move(chunk));

  Writer::Task task;
  task.is_chunk = true;
  task.bytes = bytes;
  Impl* impl = impl_.get();
  task.run = [impl, run_id, payload, min_max, rate, stop = open.stop,
              decimated = open.record_mode == "decimated",
              channels = open.channel_count](sql::Connection& c) {
    // Chunks queued behind the one that did not fit are dropped: the recording has ended.
    if (stop->stopped.load()) return;
    detail::Placement placed;
    if (decimated) {
      const summary::Buckets buckets = summary::from_block(
          payload->data, channels, payload->count, payload->first_sample, payload->t0_ns,
          1e9 / rate, kDecimatedBucketSamples);
      placed = detail::insert_summary(c, *impl, run_id, buckets, /*permanent=*/false);
    } else {
      placed = detail::insert_chunk(c, *impl, run_id, *payload, rate, *min_max);
    }
    if (!placed.stored) {
      stop->set(detail::stop_recording(c, *impl, run_id, payload->first_sample, placed.bytes));
    }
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

// One chunk's data BLOB, read a channel at a time: a slice of a float32 BLOB is read straight at
// its offset; a compact BLOB's header is read once, then only the channel's segment.
class ChunkBlob {
 public:
  explicit ChunkBlob(sql::Connection& c) : blob_(c, "sample_chunks", "data") {}

  void open(const ChunkMeta& m, std::size_t channel_count) {
    blob_.open(m.rowid);
    meta_ = &m;
    channels_ = channel_count;
    const std::size_t plain = static_cast<std::size_t>(m.count) * channel_count * sizeof(float);
    compact_ = blob_.size() != plain;
    if (compact_) {
      header_.resize(std::min(blob_.size(), codec::compact_header_bytes(channel_count)));
      blob_.read(header_, 0);
    }
  }

  // Samples [meta.k0, meta.k1) of channel c.
  void read(std::size_t c, std::vector<float>& out) {
    const ChunkMeta& m = *meta_;
    const auto n = static_cast<std::size_t>(m.k1 - m.k0);
    out.resize(n);
    if (!compact_) {
      const std::size_t offset =
          (c * static_cast<std::size_t>(m.count) + static_cast<std::size_t>(m.k0)) * sizeof(float);
      blob_.read(std::as_writable_bytes(std::span<float>(out)), offset);
      return;
    }
    const auto [b, e] = codec::compact_segment(header_, channels_, static_cast<std::size_t>(m.count),
                                               blob_.size(), c);
    segment_.resize(e - b);
    blob_.read(segment_, b);
    whole_.resize(static_cast<std::size_t>(m.count));
    codec::decode_segment(segment_, whole_);
    std::copy_n(whole_.begin() + m.k0, n, out.begin());
  }

 private:
  sql::BlobReader blob_;
  const ChunkMeta* meta_ = nullptr;
  std::size_t channels_ = 0;
  bool compact_ = false;
  std::vector<std::byte> header_, segment_;
  std::vector<float> whole_;
};

// A range query answered from stored min/max buckets (a decimated recording, or the permanent
// summary): stored buckets overlapping [from, to] come back as they are when there are at most
// max_points/2 of them, else each is folded whole into the query bucket holding its start.
SampleSeries read_buckets(sql::Connection& c, const RunRecord& run,
                          const std::vector<std::size_t>& chans, const SampleQuery& q, bool permanent) {
  SampleSeries out;
  for (std::size_t ch : chans) out.channels.push_back(run.channels[ch]);
  out.sample_rate_hz = run.sample_rate_hz;
  out.source = permanent ? "summary" : "decimated";
  out.decimated = true;
  std::int64_t data_begin = run.started_ns, data_end = run.started_ns;
  {
    auto st = c.prepare(
        "SELECT MIN(t0_ns), MAX(t_end_ns) FROM sample_summaries WHERE run_id = ? AND permanent = ?");
    st->bind(1, run.id);
    st->bind(2, static_cast<std::int64_t>(permanent));
    if (st->step() && !st->column_is_null(0)) {
      data_begin = st->column_int(0);
      data_end = st->column_int(1);
    }
  }
  const std::int64_t from = q.from_ns.value_or(data_begin);
  const std::int64_t to = q.to_ns.value_or(data_end);
  if (from > to) {
    throw InvalidArgument("from " + std::to_string(from) + " is after to " + std::to_string(to));
  }
  out.from_ns = from;
  out.to_ns = to;
  out.min.assign(chans.size(), {});
  out.max.assign(chans.size(), {});
  const double period = run.sample_rate_hz > 0 ? 1e9 / run.sample_rate_hz : 0.0;
  // Overlapping buckets, in time order.
  std::vector<std::int64_t> t0, count;
  std::vector<std::vector<float>> lo(chans.size()), hi(chans.size());
  {
    auto st = c.prepare(
        "SELECT t0_ns, buckets FROM sample_summaries WHERE run_id = ? AND permanent = ? "
        "AND t_end_ns >= ? ORDER BY t_end_ns");
    st->bind(1, run.id);
    st->bind(2, static_cast<std::int64_t>(permanent));
    st->bind(3, from);
    while (st->step()) {
      if (st->column_int(0) > to) break;
      const summary::Buckets b = summary::decode(st->column_blob(1), run.channels.size());
      for (std::size_t i = 0; i < b.size(); ++i) {
        if (b.t_end_ns[i] < from || b.t0_ns[i] > to) continue;
        t0.push_back(b.t0_ns[i]);
        count.push_back(b.count[i]);
        out.samples_in_range += b.count[i];
        out.resolution_ns = std::max(
            out.resolution_ns, b.t_end_ns[i] - b.t0_ns[i] + static_cast<std::int64_t>(std::llround(period)));
        for (std::size_t k = 0; k < chans.size(); ++k) {
          lo[k].push_back(b.min_of(chans[k], i));
          hi[k].push_back(b.max_of(chans[k], i));
        }
      }
    }
  }
  const auto buckets = static_cast<std::size_t>(q.max_points / 2);
  if (t0.size() <= buckets) {
    out.t_ns = std::move(t0);
    out.bucket_count = std::move(count);
    out.min = std::move(lo);
    out.max = std::move(hi);
    out.bucket_ns = out.resolution_ns;
    return out;
  }
  const auto span = static_cast<std::uint64_t>(to) - static_cast<std::uint64_t>(from) + 1u;
  const std::uint64_t width = std::max<std::uint64_t>(1u, span / buckets + (span % buckets != 0 ? 1u : 0u));
  out.bucket_ns = static_cast<std::int64_t>(width);
  std::size_t current = SIZE_MAX;
  for (std::size_t i = 0; i < t0.size(); ++i) {
    // A bucket that began before `from` folds into the first query bucket.
    const std::uint64_t offset = t0[i] < from ? 0 : static_cast<std::uint64_t>(t0[i]) - static_cast<std::uint64_t>(from);
    const std::size_t qb = std::min<std::size_t>(static_cast<std::size_t>(offset / width), buckets - 1);
    if (qb != current) {
      current = qb;
      out.t_ns.push_back(static_cast<std::int64_t>(static_cast<std::uint64_t>(from) + qb * width));
      out.bucket_count.push_back(0);
      for (std::size_t k = 0; k < chans.size(); ++k) {
        out.min[k].push_back(lo[k][i]);
        out.max[k].push_back(hi[k][i]);
      }
    }
    out.bucket_count.back() += count[i];
    for (std::size_t k = 0; k < chans.size(); ++k) {
      out.min[k].back() = std::min(out.min[k].back(), lo[k][i]);
      out.max[k].back() = std::max(out.max[k].back(), hi[k][i]);
    }
  }
  return out;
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

  if (run.samples == "decimated" || run.samples == "summary") {
    return read_buckets(*lease, run, chans, q, /*permanent=*/run.samples == "summary");
  }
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

  ChunkBlob blob(*lease);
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
      blob.open(m, nch);
      for (std::size_t i = 0; i < chans.size(); ++i) {
        blob.read(chans[i], buffer);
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
    blob.open(m, nch);
    for (std::size_t i = 0; i < chans.size(); ++i) blob.read(chans[i], block[i]);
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
    detail::decode_chunk(st->column_blob(4), nch, static_cast<std::size_t>(r.count), r.data);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace db
