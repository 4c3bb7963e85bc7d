// Runs: metadata, channel declarations, lifecycle (running -> completed|failed|aborted), listing.
#include "db/store_impl.hpp"
#include "db/validate.hpp"

#include <cmath>

namespace db {
namespace {

constexpr const char* kRunColumns =
    "SELECT r.id, r.kind, r.status, r.started_ns, r.ended_ns, r.gain_set_id, r.model_id, "
    "r.parent_run_id, r.config_json, r.software_version, r.metrics_json, r.status_detail, "
    "r.sample_rate_hz, r.chunk_count, r.sample_count, r.record_mode, r.samples, r.pinned, "
    "r.sample_bytes, r.storage_json FROM runs r ";

RunRecord read_run(sql::Statement& st) {
  RunRecord r;
  r.id = st.column_int(0);
  r.kind = st.column_text(1);
  r.status = st.column_text(2);
  r.started_ns = st.column_int(3);
  r.ended_ns = st.column_optional_int(4);
  r.gain_set_id = st.column_optional_int(5);
  r.model_id = st.column_optional_int(6);
  r.parent_run_id = st.column_optional_int(7);
  r.config = parse_json(st.column_text(8));
  r.software_version = st.column_text(9);
  r.metrics = parse_json(st.column_text(10));
  r.status_detail = st.column_text(11);
  r.sample_rate_hz = st.column_double(12);
  r.chunk_count = st.column_int(13);
  r.sample_count = st.column_int(14);
  r.record_mode = st.column_text(15);
  r.samples = st.column_text(16);
  r.pinned = st.column_int(17) != 0;
  r.sample_bytes = st.column_int(18);
  r.storage = parse_json(st.column_text(19));
  return r;
}

constexpr const char* kFinalStatuses[] = {"completed", "failed", "aborted"};

}  // namespace

namespace detail {

std::vector<ChannelSpec> load_channels(sql::Connection& c, std::int64_t run_id) {
  auto st = c.prepare("SELECT name, unit FROM run_channels WHERE run_id = ? ORDER BY idx");
  st->bind(1, run_id);
  std::vector<ChannelSpec> out;
  while (st->step()) out.push_back({st->column_text(0), st->column_text(1)});
  return out;
}

RunRecord load_run(sql::Connection& c, std::int64_t id) {
  RunRecord r;
  {
    auto st = c.prepare(std::string(kRunColumns) + "WHERE r.id = ?");
    st->bind(1, id);
    if (!st->step()) throw NotFound("run " + std::to_string(id) + " does not exist");
    r = read_run(*st);
  }
  r.channels = load_channels(c, id);
  return r;
}

}  // namespace detail

// Checks shared by begin_run and store_capture.
void validate_run_header(const std::string& kind, const nlohmann::json& config,
                         const std::string& software_version,
                         const std::vector<ChannelSpec>& channels, double sample_rate_hz) {
  validate::one_of("kind", kind, kRunKinds);
  validate::json_object("config", config);
  validate::text("software_version", software_version, 128, /*allow_empty=*/true);
  validate::channels(channels);
  if (!std::isfinite(sample_rate_hz) || sample_rate_hz < 0.0 || sample_rate_hz > 1e7) {
    throw InvalidArgument("sample_rate_hz " + std::to_string(sample_rate_hz) +
                          " is out of range 0..1e7");
  }
  if (!channels.empty() && sample_rate_hz <= 0.0) {
    throw InvalidArgument("sample_rate_hz must be > 0 when channels are declared, got " +
                          std::to_string(sample_rate_hz));
  }
}

// Inserts the run row and its channels; resolves model_id from the gain set when omitted.
std::int64_t insert_run(sql::Connection& c, const std::string& kind, const std::string& status,
                        std::int64_t started_ns, std::optional<std::int64_t> ended_ns,
                        std::optional<std::int64_t> gain_set_id,
                        std::optional<std::int64_t> model_id,
                        std::optional<std::int64_t> parent_run_id, const std::string& config_text,
                        const std::string& software_version,
                        const std::vector<ChannelSpec>& channels, double sample_rate_hz,
                        const std::string& detail, const std::string& record_mode) {
  detail::require_reference(c, "models", "model_id", model_id);
  detail::require_reference(c, "runs", "parent_run_id", parent_run_id);
  if (gain_set_id) {
    if (!detail::row_exists(c, "gain_sets", *gain_set_id)) {
      throw InvalidArgument("gain_set_id " + std::to_string(*gain_set_id) + " does not exist");
    }
    auto st = c.prepare("SELECT model_id FROM gain_sets WHERE id = ?");
    st->bind(1, *gain_set_id);
    st->step();
    const std::int64_t designed_on = st->column_int(0);
    if (model_id && *model_id != designed_on) {
      throw InvalidArgument("gain_set_id " + std::to_string(*gain_set_id) +
                            " was designed on model " + std::to_string(designed_on) +
                            ", not on model_id " + std::to_string(*model_id));
    }
    model_id = designed_on;
  }
  auto st = c.prepare(
      "INSERT INTO runs(kind, status, started_ns, ended_ns, gain_set_id, model_id, "
      "parent_run_id, config_json, software_version, metrics_json, status_detail, "
      "sample_rate_hz, record_mode, samples) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, '{}', ?, ?, ?, ?)");
  st->bind(1, std::string_view(kind));
  st->bind(2, std::string_view(status));
  st->bind(3, started_ns);
  st->bind(4, ended_ns);
  st->bind(5, gain_set_id);
  st->bind(6, model_id);
  st->bind(7, parent_run_id);
  st->bind(8, std::string_view(config_text));
  st->bind(9, std::string_view(software_version));
  st->bind(10, std::string_view(detail));
  st->bind(11, sample_rate_hz);
  st->bind(12, std::string_view(record_mode));
  // What it holds starts as what it records.
  st->bind(13, std::string_view(record_mode));
  st->exec();
  const std::int64_t id = c.last_insert_rowid();
  auto ch = c.prepare("INSERT INTO run_channels(run_id, idx, name, unit) VALUES (?, ?, ?, ?)");
  for (std::size_t i = 0; i < channels.size(); ++i) {
    ch->bind(1, id);
    ch->bind(2, static_cast<std::int64_t>(i));
    ch->bind(3, std::string_view(channels[i].name));
    ch->bind(4, std::string_view(channels[i].unit));
    ch->exec();
    ch->reset();
  }
  return id;
}

RunRecord Store::begin_run(const RunStart& s) {
  validate_run_header(s.kind, s.config, s.software_version, s.channels, s.sample_rate_hz);
  validate::one_of("record_mode", s.record_mode, kRecordModes);
  const std::string config_text = json_text(s.config);
  const std::int64_t started = s.started_ns.value_or(now_ns());
  RunRecord r = impl_->writer->call([&](sql::Connection& c) {
    const std::int64_t id =
        insert_run(c, s.kind, "running", started, std::nullopt, s.gain_set_id, s.model_id,
                   s.parent_run_id, config_text, s.software_version, s.channels,
                   s.sample_rate_hz, "", s.record_mode);
    return detail::load_run(c, id);
  });
  std::lock_guard lock(impl_->open_runs_mutex);
  OpenRun& open = impl_->open_runs[r.id];
  open.channel_count = r.channels.size();
  open.sample_rate_hz = r.sample_rate_hz;
  open.record_mode = r.record_mode;
  return r;
}

RunRecord Store::finish_run(std::int64_t run_id, const std::string& status,
                            const nlohmann::json& metrics, const std::string& detail,
                            std::optional<std::int64_t> ended_ns) {
  validate::one_of("status", status, kFinalStatuses);
  validate::json_object("metrics", metrics);
  validate::text("detail", detail, 1024, /*allow_empty=*/true);
  const std::string metrics_text = json_text(metrics);
  const std::int64_t ended = ended_ns.value_or(now_ns());
  // Queued chunks of this run are ahead of this task in the FIFO, so they commit first.
  RunRecord r = impl_->writer->call([&](sql::Connection& c) {
    RunRecord before = detail::load_run(c, run_id);
    if (before.status != "running") {
      throw Conflict("run " + std::to_string(run_id) + " is already " + before.status);
    }
    if (ended < before.started_ns) {
      throw InvalidArgument("ended_ns " + std::to_string(ended) + " is before started_ns " +
                            std::to_string(before.started_ns));
    }
    auto st = c.prepare(
        "UPDATE runs SET status = ?, ended_ns = ?, metrics_json = json_patch(metrics_json, ?), "
        "status_detail = ? WHERE id = ?");
    st->bind(1, std::string_view(status));
    st->bind(2, ended);
    st->bind(3, std::string_view(metrics_text));
    st->bind(4, std::string_view(detail));
    st->bind(5, run_id);
    st->exec();
    return detail::load_run(c, run_id);
  });
  std::lock_guard lock(impl_->open_runs_mutex);
  impl_->open_runs.erase(run_id);
  return r;
}

void Store::update_run_metrics(std::int64_t run_id, const nlohmann::json& metrics) {
  validate::json_object("metrics", metrics);
  const std::string metrics_text = json_text(metrics);
  impl_->writer->call([&](sql::Connection& c) {
    auto st = c.prepare("UPDATE runs SET metrics_json = json_patch(metrics_json, ?) WHERE id = ?");
    st->bind(1, std::string_view(metrics_text));
    st->bind(2, run_id);
    st->exec();
    if (c.changes() == 0) throw NotFound("run " + std::to_string(run_id) + " does not exist");
  });
}

RunRecord Store::get_run(std::int64_t run_id) const {
  auto lease = impl_->reads->acquire();
  ReadSnapshot snapshot(*lease);
  return detail::load_run(*lease, run_id);
}

RunPage Store::list_runs(const RunQuery& q) const {
  if (q.kind) validate::one_of("kind", *q.kind, kRunKinds);
  if (q.status) validate::one_of("status", *q.status, kRunStatuses);
  validate::page_size("page_size", q.page_size, kMaxPageSize);
  const std::int64_t before_id =
      q.page_token.empty() ? INT64_MAX : detail::parse_page_token("r", q.page_token);
  auto lease = impl_->reads->acquire();
  ReadSnapshot snapshot(*lease);
  RunPage page;
  {
    auto st = lease->prepare(std::string(kRunColumns) +
                             "WHERE (?1 IS NULL OR r.kind = ?1) AND (?2 IS NULL OR r.status = ?2) "
                             "AND r.id < ?3 ORDER BY r.id DESC LIMIT ?4");
    if (q.kind) {
      st->bind(1, std::string_view(*q.kind));
    } else {
      st->bind_null(1);
    }
    if (q.status) {
      st->bind(2, std::string_view(*q.status));
    } else {
      st->bind_null(2);
    }
    st->bind(3, before_id);
    st->bind(4, static_cast<std::int64_t>(q.page_size) + 1);  // one extra: is there more?
    while (st->step()) page.runs.push_back(read_run(*st));
  }
  if (page.runs.size() > static_cast<std::size_t>(q.page_size)) {
    page.runs.pop_back();
    page.next_page_token = detail::make_page_token("r", page.runs.back().id);
  }
  for (auto& r : page.runs) r.channels = detail::load_channels(*lease, r.id);
  return page;
}

}  // namespace db
