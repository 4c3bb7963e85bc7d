// Event log and machine counters.
#include "db/store_impl.hpp"
#include "db/validate.hpp"

namespace db {

std::int64_t Store::log_event(const EventInput& e) {
  validate::one_of("kind", e.kind, kEventKinds);
  validate::text("actor", e.actor, 128, /*allow_empty=*/false);
  validate::json_object("details", e.details);
  return impl_->writer->call([&](sql::Connection& c) {
    detail::require_reference(c, "runs", "run_id", e.run_id);
    return detail::insert_event(c, e);
  });
}

EventPage Store::list_events(const EventQuery& q) const {
  if (q.kind) validate::one_of("kind", *q.kind, kEventKinds);
  validate::page_size("page_size", q.page_size, kMaxPageSize);
  const std::int64_t before_id =
      q.page_token.empty() ? INT64_MAX : detail::parse_page_token("e", q.page_token);
  auto lease = impl_->reads->acquire();
  auto st = lease->prepare(
      "SELECT id, t_ns, kind, actor, run_id, details_json FROM events "
      "WHERE (?1 IS NULL OR kind = ?1) AND (?2 IS NULL OR run_id = ?2) AND id < ?3 "
      "ORDER BY id DESC LIMIT ?4");
  if (q.kind) {
    st->bind(1, std::string_view(*q.kind));
  } else {
    st->bind_null(1);
  }
  st->bind(2, q.run_id);
  st->bind(3, before_id);
  st->bind(4, static_cast<std::int64_t>(q.page_size) + 1);
  EventPage page;
  while (st->step()) {
    page.events.push_back({st->column_int(0), st->column_int(1), st->column_text(2),
                           st->column_text(3), st->column_optional_int(4),
                           parse_json(st->column_text(5))});
  }
  if (page.events.size() > static_cast<std::size_t>(q.page_size)) {
    page.events.pop_back();
    page.next_page_token = detail::make_page_token("e", page.events.back().id);
  }
  return page;
}

namespace detail {

void announce_storage_events(sql::Connection& c, Store::Impl& impl) {
  if (!impl.storage_event_observer) return;
  auto st = c.prepare(
      "SELECT id, t_ns, kind, actor, run_id, details_json FROM events WHERE id > ? ORDER BY id");
  st->bind(1, impl.announced_event_id);
  std::vector<EventRecord> fresh;
  while (st->step()) {
    impl.announced_event_id = st->column_int(0);
    if (st->column_text(2) != "storage") continue;
    fresh.push_back({st->column_int(0), st->column_int(1), st->column_text(2), st->column_text(3),
                     st->column_optional_int(4), parse_json(st->column_text(5))});
  }
  for (const auto& e : fresh) {
    try {
      impl.storage_event_observer(e);
    } catch (...) {
      // The observer's failure is its own; the next events are still announced.
    }
  }
}

}  // namespace detail

std::int64_t Store::touchdown_count() const {
  auto lease = impl_->reads->acquire();
  auto st = lease->prepare("SELECT value FROM machine_counters WHERE name = 'touchdown_count'");
  return st->step() ? st->column_int(0) : 0;
}

std::int64_t Store::increment_touchdown_count() {
  return impl_->writer->call(
      [](sql::Connection& c) { return detail::increment_counter(c, "touchdown_count"); });
}

}  // namespace db
