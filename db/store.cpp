#include "db/store.hpp"

#include "db/schema.hpp"
#include "db/store_impl.hpp"
#include "db/validate.hpp"

namespace db {
namespace {

// Crash recovery: a run left `running` by a previous process ended when that process died.
// Its end time is its last stored sample (or its start when it has none).
std::vector<std::int64_t> abort_interrupted_runs(sql::Connection& c) {
  std::vector<std::int64_t> ids;
  {
    auto st = c.prepare("SELECT id FROM runs WHERE status = 'running' ORDER BY id");
    while (st->step()) ids.push_back(st->column_int(0));
  }
  if (ids.empty()) return ids;
  sql::Transaction tx(c, /*immediate=*/true);
  for (const std::int64_t id : ids) {
    std::int64_t chunks = 0;
    std::int64_t samples = 0;
    {
      auto st = c.prepare(
          "UPDATE runs SET status = 'aborted', "
          "ended_ns = COALESCE((SELECT MAX(t_end_ns) FROM sample_chunks WHERE run_id = ?1), "
          "(SELECT MAX(t_end_ns) FROM sample_summaries WHERE run_id = ?1), "
          "started_ns), status_detail = ?2 WHERE id = ?1");
      st->bind(1, id);
      st->bind(2, std::string_view("interrupted: the server stopped while the run was running"));
      st->exec();
    }
    {
      auto st = c.prepare(
          "SELECT COUNT(*), COALESCE(SUM(sample_count), 0) FROM sample_chunks WHERE run_id = ?1 "
          "UNION ALL SELECT COUNT(*), COALESCE(SUM(sample_count), 0) FROM sample_summaries "
          "WHERE run_id = ?1 AND permanent = 0");
      st->bind(1, id);
      while (st->step()) {
        chunks += st->column_int(0);
        samples += st->column_int(1);
      }
    }
    EventInput event;
    event.kind = "recovery";
    event.actor = "server";
    event.run_id = id;
    event.details = {{"action", "run_aborted"},
                     {"reason", "interrupted run found at start-up"},
                     {"chunks_kept", chunks},
                     {"samples_kept", samples}};
    detail::insert_event(c, event);
  }
  tx.commit();
  return ids;
}

}  // namespace

Store::Store(const std::filesystem::path& path, StoreOptions options)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path.string();
  impl_->options = options;
  if (options.busy_timeout_ms < 0) {
    throw InvalidArgument("busy_timeout_ms must be >= 0, got " +
                          std::to_string(options.busy_timeout_ms));
  }
  auto writer_connection =
      std::make_unique<sql::Connection>(impl_->path, /*read_only=*/false, options.busy_timeout_ms);
  set_storage_limits(options.budget_bytes, options.free_floor_bytes);
  impl_->schema_version = schema::migrate(*writer_connection, schema::latest_version());
  {
    auto st = writer_connection->prepare("PRAGMA page_size");
    if (st->step()) impl_->page_size = st->column_int(0);
  }
  // Evicting a run frees its pages without overwriting them (the default of this SQLite build
  // zeroes every freed page, writing as much as was evicted), and the WAL is cut back after a
  // checkpoint instead of keeping its largest size on the disk.
  writer_connection->exec("PRAGMA secure_delete=FAST; PRAGMA journal_size_limit=67108864;");
  recovered_run_ids_ = abort_interrupted_runs(*writer_connection);
  impl_->reads = std::make_unique<ReadPool>(impl_->path, options.read_connections,
                                            options.busy_timeout_ms, options.read_mmap_bytes);
  Writer::Options wo;
  wo.capacity_tasks = options.queue_capacity_tasks;
  wo.capacity_bytes = options.queue_capacity_bytes;
  wo.batch_interval = std::chrono::milliseconds(options.batch_interval_ms);
  wo.max_batch_tasks = options.max_batch_tasks;
  wo.after_commit = [impl = impl_.get()](sql::Connection& c) { detail::announce_storage_events(c, *impl); };
  impl_->writer = std::make_unique<Writer>(std::move(writer_connection), wo);
}

void Store::set_storage_event_observer(std::function<void(const EventRecord&)> observer) {
  impl_->writer->call([&](sql::Connection& c) {
    auto st = c.prepare("SELECT COALESCE(MAX(id), 0) FROM events");
    impl_->announced_event_id = st->step() ? st->column_int(0) : 0;
    impl_->storage_event_observer = std::move(observer);
  });
}

Store::~Store() {
  // The writer drains its queue before the read pool and the impl go away.
  impl_->writer.reset();
}

int Store::schema_version() const { return impl_->schema_version; }
int Store::latest_schema_version() { return schema::latest_version(); }

void Store::flush() { impl_->writer->flush(); }

WriterStats Store::writer_stats() const { return impl_->writer->stats(); }

std::string Store::integrity_check() const {
  auto lease = impl_->reads->acquire();
  auto st = lease->prepare("PRAGMA integrity_check");
  std::string result;
  while (st->step()) {
    if (!result.empty()) result += "\n";
    result += st->column_text(0);
  }
  return result;
}

namespace detail {

bool row_exists(sql::Connection& c, const char* table, std::int64_t id) {
  auto st = c.prepare(std::string("SELECT 1 FROM ") + table + " WHERE id = ?");
  st->bind(1, id);
  return st->step();
}

void require_reference(sql::Connection& c, const char* table, const char* field,
                       std::optional<std::int64_t> id) {
  if (id && !row_exists(c, table, *id)) {
    throw InvalidArgument(std::string(field) + " " + std::to_string(*id) + " does not exist");
  }
}

std::string make_page_token(const char* prefix, std::int64_t last_id) {
  return std::string(prefix) + std::to_string(last_id);
}

std::int64_t parse_page_token(const char* prefix, const std::string& token) {
  const std::string p(prefix);
  const auto bad = [&] {
    return InvalidArgument("page_token " + validate::quote(token) +
                           " is not a token this server issued");
  };
  if (token.size() <= p.size() || token.size() > p.size() + 19 || token.compare(0, p.size(), p) != 0) {
    throw bad();
  }
  std::int64_t v = 0;
  for (std::size_t i = p.size(); i < token.size(); ++i) {
    if (token[i] < '0' || token[i] > '9') throw bad();
    v = v * 10 + (token[i] - '0');
  }
  if (v <= 0) throw bad();
  return v;
}

std::int64_t insert_event(sql::Connection& c, const EventInput& event) {
  auto st = c.prepare(
      "INSERT INTO events(t_ns, kind, actor, run_id, details_json) VALUES (?, ?, ?, ?, ?)");
  st->bind(1, event.t_ns.value_or(now_ns()));
  st->bind(2, std::string_view(event.kind));
  st->bind(3, std::string_view(event.actor));
  st->bind(4, event.run_id);
  st->bind(5, std::string_view(json_text(event.details)));
  st->exec();
  return c.last_insert_rowid();
}

std::int64_t increment_counter(sql::Connection& c, const char* name) {
  {
    auto st = c.prepare(
        "INSERT INTO machine_counters(name, value) VALUES (?1, 1) "
        "ON CONFLICT(name) DO UPDATE SET value = value + 1");
    st->bind(1, std::string_view(name));
    st->exec();
  }
  auto st = c.prepare("SELECT value FROM machine_counters WHERE name = ?");
  st->bind(1, std::string_view(name));
  if (!st->step()) throw StorageError(std::string("counter ") + name + " vanished");
  return st->column_int(0);
}

}  // namespace detail
}  // namespace db
