// Budget and retention: storage accounting, eviction of the oldest ended runs' samples into a
// permanent min/max summary, pins, a recording that cannot fit, the storage status.
#include "db/sample_codec.hpp"
#include "db/storage_budget.hpp"
#include "db/store_impl.hpp"
#include "db/validate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace db {
namespace {

std::int64_t freelist_bytes(sql::Connection& c, std::int64_t page_size) {
  auto st = c.prepare("PRAGMA freelist_count");
  return st->step() ? st->column_int(0) * page_size : 0;
}

// Human-readable bytes for messages: "13.4 kB", "8.0 MB" (SI, like df -H).
std::string bytes_text(std::int64_t b) {
  char buf[32];
  const double v = static_cast<double>(b);
  if (b < 1000) {
    std::snprintf(buf, sizeof buf, "%lld B", static_cast<long long>(b));
  } else if (v < 1e6) {
    std::snprintf(buf, sizeof buf, "%.1f kB", v / 1e3);
  } else if (v < 1e9) {
    std::snprintf(buf, sizeof buf, "%.1f MB", v / 1e6);
  } else {
    std::snprintf(buf, sizeof buf, "%.2f GB", v / 1e9);
  }
  return buf;
}

// How many bytes must be freed before `bytes` more fit: over the budget, or (when the file has to
// grow for them) below the free-space floor. 0 when they fit.
std::int64_t room_deficit(sql::Connection& c, const Store::Impl& impl, std::int64_t bytes) {
  const auto budget = impl.budget();
  const std::int64_t floor = impl.free_floor_bytes.load();
  std::int64_t need = 0;
  if (budget) need = std::max(need, detail::used_sample_bytes(c) + bytes - *budget);
  if (floor > 0) {
    const std::int64_t growth = std::max<std::int64_t>(0, bytes - freelist_bytes(c, impl.page_size));
    if (growth > 0) {
      if (const auto free = impl.free_space(); free && *free - growth < floor) {
        need = std::max(need, growth);
      }
    }
  }
  return need;
}

// Oldest ended, unpinned run with evictable samples other than `except` (uses runs_evictable).
std::optional<std::int64_t> eviction_candidate(sql::Connection& c, std::int64_t except) {
  auto st = c.prepare(
      "SELECT id FROM runs WHERE sample_bytes > 0 AND pinned = 0 AND status <> 'running' "
      "AND id <> ? ORDER BY ended_ns, id LIMIT 1");
  st->bind(1, except);
  if (!st->step()) return std::nullopt;
  return st->column_int(0);
}

std::int64_t evictable_bytes(sql::Connection& c, std::int64_t except) {
  auto st = c.prepare(
      "SELECT COALESCE(SUM(sample_bytes), 0) FROM runs WHERE sample_bytes > 0 AND pinned = 0 "
      "AND status <> 'running' AND id <> ?");
  st->bind(1, except);
  return st->step() ? st->column_int(0) : 0;
}

// Coarsens a stream of buckets by merging every `group` consecutive ones, across the pieces.
class Coarsener {
 public:
  Coarsener(std::size_t channels, std::size_t group) : group_(std::max<std::size_t>(1, group)) {
    done_.channels = pending_.channels = channels;
  }
  void add(const summary::Buckets& b) {
    summary::concat(pending_, b);
    if (pending_.size() >= 8 * group_) flush(false);
  }
  summary::Buckets finish() {
    flush(true);
    return std::move(done_);
  }

 private:
  void flush(bool all) {
    const std::size_t whole = all ? pending_.size() : pending_.size() / group_ * group_;
    if (whole == 0) return;
    summary::concat(done_, summary::merge(summary::slice(pending_, 0, whole), group_));
    pending_ = summary::slice(pending_, whole, pending_.size());
  }
  std::size_t group_;
  summary::Buckets done_, pending_;
};

// The permanent summary of a run's evictable samples.
summary::Buckets build_summary(sql::Connection& c, const RunRecord& run) {
  const std::size_t nch = run.channels.size();
  const double period = 1e9 / run.sample_rate_hz;
  if (run.samples == "decimated") {
    std::int64_t fine = 0;
    {
      auto st = c.prepare(
          "SELECT COALESCE(SUM(bucket_count), 0) FROM sample_summaries WHERE run_id = ? AND permanent = 0");
      st->bind(1, run.id);
      if (st->step()) fine = st->column_int(0);
    }
    Coarsener coarse(nch, static_cast<std::size_t>(
                              (fine + summary::kSummaryMaxBuckets - 1) / summary::kSummaryMaxBuckets));
    auto st = c.prepare(
        "SELECT buckets FROM sample_summaries WHERE run_id = ? AND permanent = 0 ORDER BY first_sample");
    st->bind(1, run.id);
    while (st->step()) coarse.add(summary::decode(st->column_blob(0), nch));
    return coarse.finish();
  }
  if (run.chunk_count > summary::kSummaryMaxBuckets) {
    // Coarser than a chunk: the chunks' own min/max answer without decoding any sample.
    Coarsener coarse(nch, static_cast<std::size_t>((run.chunk_count + summary::kSummaryMaxBuckets - 1) /
                                                   summary::kSummaryMaxBuckets));
    auto st = c.prepare(
        "SELECT first_sample, sample_count, t0_ns, t_end_ns, minmax FROM sample_chunks "
        "WHERE run_id = ? ORDER BY first_sample");
    st->bind(1, run.id);
    summary::Buckets one;
    one.channels = nch;
    std::vector<float> mm;
    while (st->step()) {
      one.first_sample = {st->column_int(0)};
      one.count = {st->column_int(1)};
      one.t0_ns = {st->column_int(2)};
      one.t_end_ns = {st->column_int(3)};
      const auto blob = st->column_blob(4);
      mm.resize(blob.size() / sizeof(float));
      codec::decode(blob, mm);
      if (mm.size() != 2 * nch) throw StorageError("chunk min/max of run " + std::to_string(run.id) + " has the wrong size");
      one.min.resize(nch);
      one.max.resize(nch);
      for (std::size_t ch = 0; ch < nch; ++ch) {
        one.min[ch] = mm[2 * ch];
        one.max[ch] = mm[2 * ch + 1];
      }
      coarse.add(one);
    }
    return coarse.finish();
  }
  // Finer than a chunk: decode each chunk into buckets of `width` samples.
  const std::int64_t width = std::max<std::int64_t>(
      kDecimatedBucketSamples, (run.sample_count + summary::kSummaryMaxBuckets - 1) / summary::kSummaryMaxBuckets);
  summary::Buckets all;
  all.channels = nch;
  auto st = c.prepare(
      "SELECT first_sample, sample_count, t0_ns, data FROM sample_chunks WHERE run_id = ? ORDER BY first_sample");
  st->bind(1, run.id);
  std::vector<float> data;
  while (st->step()) {
    const std::int64_t first = st->column_int(0), count = st->column_int(1), t0 = st->column_int(2);
    detail::decode_chunk(st->column_blob(3), nch, static_cast<std::size_t>(count), data);
    summary::concat(all, summary::from_block(data, nch, count, first, t0, period, width));
  }
  return all;
}

}  // namespace

std::optional<std::int64_t> Store::Impl::free_space() const {
  if (options.free_space_probe) return options.free_space_probe();
  return free_space_bytes(path);
}

namespace detail {

std::string no_full_rate_samples(const RunRecord& run) {
  const std::string id = "run " + std::to_string(run.id);
  if (run.samples == "decimated") {
    return id + " was recorded decimated (min/max of every " + std::to_string(kDecimatedBucketSamples) +
           " samples): it has no full-rate samples; its traces plot from GET /api/runs/" +
           std::to_string(run.id) + "/samples";
  }
  if (run.storage.contains("evicted")) {
    return id + "'s full-rate samples were evicted to stay within the storage budget; its min/max summary "
           "remains and plots from GET /api/runs/" + std::to_string(run.id) + "/samples";
  }
  if (run.storage.contains("deleted")) {
    return id + "'s samples were deleted by " + run.storage["deleted"].value("by", std::string("an operator")) +
           (run.samples == "summary" ? "; its min/max summary remains" : "");
  }
  return id + " was recorded with record_mode 'none': it has no samples";
}

std::int64_t used_sample_bytes(sql::Connection& c) {
  auto st = c.prepare("SELECT value FROM machine_counters WHERE name = 'sample_bytes'");
  return st->step() ? st->column_int(0) : 0;
}

void add_sample_bytes(sql::Connection& c, std::int64_t run_id, std::int64_t delta) {
  {
    auto st = c.prepare("UPDATE runs SET sample_bytes = sample_bytes + ? WHERE id = ?");
    st->bind(1, delta);
    st->bind(2, run_id);
    st->exec();
  }
  auto st = c.prepare("UPDATE machine_counters SET value = value + ? WHERE name = 'sample_bytes'");
  st->bind(1, delta);
  st->exec();
}

bool make_room(sql::Connection& c, Store::Impl& impl, std::int64_t run_id, std::int64_t bytes) {
  if (!impl.budget() && impl.free_floor_bytes.load() <= 0) return true;
  std::int64_t need = room_deficit(c, impl, bytes);
  if (need <= 0) return true;
  if (evictable_bytes(c, run_id) < need) return false;  // evicting everything would not do
  // Evictions and this row stand or fall together: if it still does not fit, nothing is evicted.
  c.exec("SAVEPOINT make_room");
  try {
    while (need > 0) {
      const auto victim = eviction_candidate(c, run_id);
      if (!victim) {
        c.exec("ROLLBACK TO make_room");
        c.exec("RELEASE make_room");
        return false;
      }
      remove_samples(c, impl, *victim, "evicted", "server");
      need = room_deficit(c, impl, bytes);
    }
    c.exec("RELEASE make_room");
  } catch (...) {
    c.exec("ROLLBACK TO make_room");
    c.exec("RELEASE make_room");
    throw;
  }
  return true;
}

Placement insert_summary(sql::Connection& c, Store::Impl& impl, std::int64_t run_id,
                         const summary::Buckets& buckets, bool permanent) {
  std::vector<std::vector<std::byte>> rows;
  std::vector<summary::Buckets> pieces;
  std::int64_t bytes = 0;
  for (std::size_t b = 0; b < buckets.size(); b += summary::kRowBuckets) {
    pieces.push_back(summary::slice(buckets, b, b + summary::kRowBuckets));
    rows.push_back(summary::encode(pieces.back()));
    bytes += summary_storage_bytes(static_cast<std::int64_t>(rows.back().size()), impl.page_size);
  }
  if (!permanent && !make_room(c, impl, run_id, bytes)) return {false, bytes};
  auto st = c.prepare(
      "INSERT INTO sample_summaries(run_id, permanent, first_sample, sample_count, t0_ns, t_end_ns, "
      "bucket_count, widest_ns, buckets) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const summary::Buckets& p = pieces[i];
    std::int64_t samples = 0;
    for (const std::int64_t n : p.count) samples += n;
    st->bind(1, run_id);
    st->bind(2, static_cast<std::int64_t>(permanent));
    st->bind(3, p.first_sample.front());
    st->bind(4, samples);
    st->bind(5, p.t0_ns.front());
    st->bind(6, p.t_end_ns.back());
    st->bind(7, static_cast<std::int64_t>(p.size()));
    st->bind(8, summary::widest_ns(p));
    st->bind_blob(9, rows[i]);
    st->exec();
    st->reset();
  }
  if (!permanent) add_sample_bytes(c, run_id, bytes);
  return {true, bytes};
}

std::int64_t remove_samples(sql::Connection& c, Store::Impl& impl, std::int64_t run_id,
                            const char* reason, const std::string& actor) {
  const RunRecord run = load_run(c, run_id);
  const bool has_chunks = run.samples == "full" && run.chunk_count > 0;
  const bool has_fine = run.samples == "decimated";
  if (!has_chunks && !has_fine) return 0;
  std::int64_t samples = run.sample_count;
  if (has_fine) {
    auto st = c.prepare("SELECT COALESCE(SUM(sample_count), 0) FROM sample_summaries WHERE run_id = ? AND permanent = 0");
    st->bind(1, run_id);
    if (st->step()) samples = st->column_int(0);
  }
  const summary::Buckets permanent = build_summary(c, run);
  {
    auto st = c.prepare(has_chunks ? "DELETE FROM sample_chunks WHERE run_id = ?"
                                   : "DELETE FROM sample_summaries WHERE run_id = ? AND permanent = 0");
    st->bind(1, run_id);
    st->exec();
  }
  if (permanent.size() > 0) insert_summary(c, impl, run_id, permanent, /*permanent=*/true);
  const nlohmann::json fact = {{"time_ns", now_ns()},
                               {"bytes", run.sample_bytes},
                               {"samples", samples},
                               {"chunks", run.chunk_count},
                               {"by", actor},
                               {"summary_buckets", static_cast<std::int64_t>(permanent.size())}};
  {
    auto st = c.prepare(
        "UPDATE runs SET samples = ?, chunk_count = 0, sample_count = 0, sample_bytes = 0, "
        "storage_json = json_set(storage_json, ?, json(?)) WHERE id = ?");
    st->bind(1, std::string_view(permanent.size() > 0 ? "summary" : "none"));
    st->bind(2, std::string_view(std::string("$.") + reason));
    st->bind(3, std::string_view(fact.dump()));
    st->bind(4, run_id);
    st->exec();
  }
  {
    auto st = c.prepare("UPDATE machine_counters SET value = value - ? WHERE name = 'sample_bytes'");
    st->bind(1, run.sample_bytes);
    st->exec();
  }
  EventInput e;
  e.kind = "storage";
  e.actor = actor;
  e.run_id = run_id;
  e.details = {{"action", std::string("samples_") + reason},
               {"run_id", run_id},
               {"bytes_freed", run.sample_bytes},
               {"samples", samples},
               {"summary_buckets", static_cast<std::int64_t>(permanent.size())},
               {"used_bytes", used_sample_bytes(c)}};
  if (const auto budget = impl.budget()) e.details["budget_bytes"] = *budget;
  insert_event(c, e);
  return run.sample_bytes;
}

std::string stop_recording(sql::Connection& c, Store::Impl& impl, std::int64_t run_id,
                           std::int64_t at_sample, std::int64_t bytes_needed) {
  const auto budget = impl.budget();
  const std::int64_t floor = impl.free_floor_bytes.load();
  const std::int64_t used = used_sample_bytes(c);
  std::int64_t pinned = 0, pinned_runs = 0, own = 0;
  {
    auto st = c.prepare("SELECT COALESCE(SUM(sample_bytes), 0), COUNT(*) FROM runs WHERE pinned = 1 AND id <> ?");
    st->bind(1, run_id);
    if (st->step()) {
      pinned = st->column_int(0);
      pinned_runs = st->column_int(1);
    }
  }
  {
    auto st = c.prepare("SELECT sample_bytes FROM runs WHERE id = ?");
    st->bind(1, run_id);
    if (st->step()) own = st->column_int(0);
  }
  std::string why;
  std::string cause;
  if (budget && used + bytes_needed > *budget) {
    cause = "budget";
    why = "does not fit the storage budget of " + bytes_text(*budget) +
          " even after evicting every ended, unpinned run's samples: " + bytes_text(own) +
          " are this run's own, " + bytes_text(pinned) + " in " + std::to_string(pinned_runs) +
          " pinned run(s), " + bytes_text(std::max<std::int64_t>(0, used - own - pinned)) +
          " in other running or unfinished runs";
  } else {
    cause = "free_space_floor";
    const auto free = impl.free_space();
    why = "would leave less than the free-space floor of " + bytes_text(floor) +
          " on the disk (" + (free ? bytes_text(*free) : std::string("unknown")) +
          " free) even after evicting every ended, unpinned run's samples";
  }
  const std::string message = "run " + std::to_string(run_id) + ": recording ended at sample " +
                              std::to_string(at_sample) + ": its next " + bytes_text(bytes_needed) +
                              " " + why +
                              ". The run goes on without samples; unpin runs, delete samples or raise "
                              "storage.budget_bytes to record again";
  const nlohmann::json fact = {{"time_ns", now_ns()},
                               {"at_sample", at_sample},
                               {"cause", cause},
                               {"reason", message}};
  {
    auto st = c.prepare("UPDATE runs SET storage_json = json_set(storage_json, '$.recording_stopped', json(?)) WHERE id = ?");
    st->bind(1, std::string_view(fact.dump()));
    st->bind(2, run_id);
    st->exec();
  }
  EventInput e;
  e.kind = "storage";
  e.actor = "server";
  e.run_id = run_id;
  e.details = {{"action", "recording_stopped"}, {"run_id", run_id}, {"at_sample", at_sample},
               {"cause", cause},  {"bytes_needed", bytes_needed}, {"used_bytes", used},
               {"pinned_bytes", pinned}, {"reason", message}};
  if (budget) e.details["budget_bytes"] = *budget;
  insert_event(c, e);
  {
    std::lock_guard lock(impl.status_mutex);
    impl.last_recording_stopped = fact;
    impl.last_recording_stopped["run_id"] = run_id;
  }
  return message;
}

}  // namespace detail

std::int64_t Store::delete_samples(std::int64_t run_id, const std::string& actor) {
  validate::text("actor", actor, 256, /*allow_empty=*/false);
  return impl_->writer->call([&](sql::Connection& c) {
    const RunRecord run = detail::load_run(c, run_id);
    if (run.status == "running")
      throw Conflict("run " + std::to_string(run_id) + " is still running: its samples are being recorded");
    std::int64_t samples = run.sample_count;
    if (run.samples == "decimated") {
      auto st = c.prepare("SELECT COALESCE(SUM(sample_count), 0) FROM sample_summaries WHERE run_id = ? AND permanent = 0");
      st->bind(1, run_id);
      if (st->step()) samples = st->column_int(0);
    }
    detail::remove_samples(c, *impl_, run_id, "deleted", actor);
    const nlohmann::json note = {{"samples_deleted",
                                  {{"samples", samples}, {"chunks", run.chunk_count},
                                   {"time_ns", now_ns()}, {"by", actor}}}};
    auto upd = c.prepare("UPDATE runs SET metrics_json = json_patch(metrics_json, ?) WHERE id = ?");
    const std::string text = note.dump();
    upd->bind(1, std::string_view(text));
    upd->bind(2, run_id);
    upd->exec();
    return samples;
  });
}

namespace {

RunRecord set_pin(Store::Impl& impl, std::int64_t run_id, const std::string& actor, bool pin) {
  validate::text("actor", actor, 256, /*allow_empty=*/false);
  return impl.writer->call([&](sql::Connection& c) {
    const RunRecord run = detail::load_run(c, run_id);
    if (pin && !run.pinned) {
      const bool nothing = run.samples == "summary" || run.samples == "none" ||
                           (run.status != "running" && run.sample_bytes == 0);
      if (nothing) {
        throw Conflict("run " + std::to_string(run_id) + " keeps no samples to pin (" +
                       (run.samples == "summary"
                            ? std::string("its samples are gone; its min/max summary is kept for ever anyway")
                            : std::string("it recorded none")) +
                       ")");
      }
    }
    if (run.pinned == pin) return run;
    {
      auto st = c.prepare("UPDATE runs SET pinned = ? WHERE id = ?");
      st->bind(1, static_cast<std::int64_t>(pin));
      st->bind(2, run_id);
      st->exec();
    }
    EventInput e;
    e.kind = "storage";
    e.actor = actor;
    e.run_id = run_id;
    e.details = {{"action", pin ? "pinned" : "unpinned"}, {"run_id", run_id}, {"bytes", run.sample_bytes}};
    detail::insert_event(c, e);
    return detail::load_run(c, run_id);
  });
}

}  // namespace

RunRecord Store::pin_run(std::int64_t run_id, const std::string& actor) {
  return set_pin(*impl_, run_id, actor, true);
}

RunRecord Store::unpin_run(std::int64_t run_id, const std::string& actor) {
  return set_pin(*impl_, run_id, actor, false);
}

void Store::set_storage_limits(std::optional<std::int64_t> budget_bytes, std::int64_t free_floor_bytes) {
  if (budget_bytes && *budget_bytes < 0) {
    throw InvalidArgument("budget_bytes must be >= 0, got " + std::to_string(*budget_bytes));
  }
  if (free_floor_bytes < 0) {
    throw InvalidArgument("free_floor_bytes must be >= 0, got " + std::to_string(free_floor_bytes));
  }
  impl_->budget_bytes.store(budget_bytes.value_or(-1));
  impl_->free_floor_bytes.store(free_floor_bytes);
}

StorageStatus Store::storage_status() const {
  StorageStatus s;
  s.budget_bytes = impl_->budget();
  s.free_floor_bytes = impl_->free_floor_bytes.load();
  s.disk_free_bytes = impl_->free_space();
  {
    std::lock_guard lock(impl_->status_mutex);
    s.last_recording_stopped = impl_->last_recording_stopped;
  }
  auto lease = impl_->reads->acquire();
  ReadSnapshot snapshot(*lease);
  s.used_bytes = detail::used_sample_bytes(*lease);
  {
    auto st = lease->prepare(
        "SELECT COALESCE(SUM(sample_bytes), 0), COUNT(*) FROM runs WHERE pinned = 1");
    if (st->step()) {
      s.pinned_bytes = st->column_int(0);
      s.pinned_runs = st->column_int(1);
    }
  }
  {
    auto st = lease->prepare(
        "SELECT COUNT(*), COALESCE(SUM(json_extract(storage_json, '$.evicted.bytes')), 0) FROM runs "
        "WHERE json_extract(storage_json, '$.evicted') IS NOT NULL");
    if (st->step()) {
      s.evicted_runs = st->column_int(0);
      s.evicted_bytes = st->column_int(1);
    }
  }
  {
    auto st = lease->prepare("SELECT COALESCE(SUM(length(buckets)), 0) FROM sample_summaries WHERE permanent = 1");
    if (st->step()) s.summary_bytes = st->column_int(0);
  }
  {
    auto st = lease->prepare("PRAGMA page_count");
    if (st->step()) s.file_bytes = st->column_int(0) * impl_->page_size;
  }
  return s;
}

std::optional<std::string> Store::recording_stopped(std::int64_t run_id) const {
  const RunRecord run = get_run(run_id);
  const auto it = run.storage.find("recording_stopped");
  if (it == run.storage.end() || !it->contains("reason")) return std::nullopt;
  return (*it)["reason"].get<std::string>();
}

}  // namespace db
