// Gain sets: versioned per lineage name, immutable once a run refers to them; activation history.
#include "db/store_impl.hpp"
#include "db/validate.hpp"

namespace db {
namespace {

constexpr const char* kGainSetColumns =
    "SELECT g.id, g.model_id, g.name, g.version, g.method, g.inputs_json, g.matrices_json, "
    "g.closed_loop_poles_json, g.observer_poles_json, g.stable, g.verdict_json, g.created_ns, "
    "EXISTS(SELECT 1 FROM runs r WHERE r.gain_set_id = g.id), "
    "COALESCE((SELECT a.gain_set_id FROM gain_set_activations a ORDER BY a.id DESC LIMIT 1) "
    "= g.id, 0) FROM gain_sets g ";

GainSetRecord read_gain_set(sql::Statement& st) {
  GainSetRecord g;
  g.id = st.column_int(0);
  g.model_id = st.column_int(1);
  g.name = st.column_text(2);
  g.version = st.column_int(3);
  g.method = st.column_text(4);
  g.inputs = parse_json(st.column_text(5));
  g.matrices = parse_json(st.column_text(6));
  g.closed_loop_poles = parse_json(st.column_text(7));
  g.observer_poles = parse_json(st.column_text(8));
  g.stable = st.column_int(9) != 0;
  g.verdict = parse_json(st.column_text(10));
  g.created_ns = st.column_int(11);
  g.in_use = st.column_int(12) != 0;
  g.active = st.column_int(13) != 0;
  return g;
}

}  // namespace

namespace detail {
GainSetRecord load_gain_set(sql::Connection& c, std::int64_t id) {
  auto st = c.prepare(std::string(kGainSetColumns) + "WHERE g.id = ?");
  st->bind(1, id);
  if (!st->step()) throw NotFound("gain set " + std::to_string(id) + " does not exist");
  return read_gain_set(*st);
}
}  // namespace detail

GainSetRecord Store::create_gain_set(const GainSetInput& in) {
  validate::identifier("name", in.name);
  validate::method_name("method", in.method);
  validate::json_object("inputs", in.inputs);
  validate::json_object("matrices", in.matrices);
  validate::json_array("closed_loop_poles", in.closed_loop_poles);
  validate::json_array("observer_poles", in.observer_poles);
  const nlohmann::json verdict = in.verdict.is_null() ? nlohmann::json::object() : in.verdict;
  validate::json_object("verdict", verdict);
  const std::string texts[] = {json_text(in.inputs), json_text(in.matrices),
                               json_text(in.closed_loop_poles), json_text(in.observer_poles),
                               json_text(verdict)};
  return impl_->writer->call([&](sql::Connection& c) {
    detail::require_reference(c, "models", "model_id", in.model_id);
    auto st = c.prepare(
        "INSERT INTO gain_sets(model_id, name, version, method, inputs_json, matrices_json, "
        "closed_loop_poles_json, observer_poles_json, stable, verdict_json, created_ns) "
        "VALUES (?1, ?2, (SELECT COALESCE(MAX(version), 0) + 1 FROM gain_sets WHERE name = ?2), "
        "?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)");
    st->bind(1, in.model_id);
    st->bind(2, std::string_view(in.name));
    st->bind(3, std::string_view(in.method));
    for (int i = 0; i < 4; ++i) st->bind(4 + i, std::string_view(texts[i]));
    st->bind(8, static_cast<std::int64_t>(in.stable ? 1 : 0));
    st->bind(9, std::string_view(texts[4]));
    st->bind(10, now_ns());
    st->exec();
    return detail::load_gain_set(c, c.last_insert_rowid());
  });
}

void Store::delete_gain_set(std::int64_t id) {
  impl_->writer->call([&](sql::Connection& c) {
    const GainSetRecord g = detail::load_gain_set(c, id);
    if (g.in_use) {
      throw Conflict("gain set " + std::to_string(id) +
                     " cannot be deleted: a run used it, so it is immutable");
    }
    auto act = c.prepare("SELECT COUNT(*) FROM gain_set_activations WHERE gain_set_id = ?");
    act->bind(1, id);
    act->step();
    if (act->column_int(0) > 0) {
      throw Conflict("gain set " + std::to_string(id) +
                     " cannot be deleted: it appears in the activation history");
    }
    auto st = c.prepare("DELETE FROM gain_sets WHERE id = ?");
    st->bind(1, id);
    st->exec();
  });
}

GainSetRecord Store::get_gain_set(std::int64_t id) const {
  auto lease = impl_->reads->acquire();
  return detail::load_gain_set(*lease, id);
}

GainSetPage Store::list_gain_sets(const GainSetQuery& q) const {
  validate::page_size("page_size", q.page_size, kMaxPageSize);
  const std::int64_t before_id =
      q.page_token.empty() ? INT64_MAX : detail::parse_page_token("g", q.page_token);
  auto lease = impl_->reads->acquire();
  auto st = lease->prepare(std::string(kGainSetColumns) +
                           "WHERE (?1 IS NULL OR g.model_id = ?1) AND g.id < ?2 ORDER BY g.id DESC LIMIT ?3");
  st->bind(1, q.model_id);
  st->bind(2, before_id);
  st->bind(3, static_cast<std::int64_t>(q.page_size) + 1);  // one extra: is there more?
  GainSetPage page;
  while (st->step()) page.gain_sets.push_back(read_gain_set(*st));
  if (page.gain_sets.size() > static_cast<std::size_t>(q.page_size)) {
    page.gain_sets.pop_back();
    page.next_page_token = detail::make_page_token("g", page.gain_sets.back().id);
  }
  return page;
}

GainSetActivation Store::activate_gain_set(std::int64_t id, const std::string& actor) {
  validate::text("actor", actor, 128, /*allow_empty=*/false);
  return impl_->writer->call([&](sql::Connection& c) {
    const GainSetRecord g = detail::load_gain_set(c, id);
    if (!g.stable) {
      throw Conflict("gain set " + std::to_string(id) +
                     " cannot be activated: its stability verdict is 'unstable'");
    }
    GainSetActivation a;
    a.gain_set_id = id;
    a.activated_ns = now_ns();
    a.actor = actor;
    auto st = c.prepare(
        "INSERT INTO gain_set_activations(gain_set_id, activated_ns, actor) VALUES (?, ?, ?)");
    st->bind(1, id);
    st->bind(2, a.activated_ns);
    st->bind(3, std::string_view(actor));
    st->exec();
    a.id = c.last_insert_rowid();
    return a;
  });
}

GainSetActivation Store::clear_active_gain_set(const std::string& actor, const std::string& reason) {
  validate::text("actor", actor, 128, /*allow_empty=*/false);
  validate::text("reason", reason, 4096, /*allow_empty=*/false);
  return impl_->writer->call([&](sql::Connection& c) {
    GainSetActivation a;
    a.activated_ns = now_ns();
    a.actor = actor;
    a.reason = reason;
    auto st = c.prepare("INSERT INTO gain_set_activations(gain_set_id, activated_ns, actor, reason) VALUES (NULL, ?, ?, ?)");
    st->bind(1, a.activated_ns);
    st->bind(2, std::string_view(actor));
    st->bind(3, std::string_view(reason));
    st->exec();
    a.id = c.last_insert_rowid();
    return a;
  });
}

std::optional<GainSetRecord> Store::active_gain_set() const {
  auto lease = impl_->reads->acquire();
  auto st = lease->prepare(
      "SELECT gain_set_id FROM gain_set_activations ORDER BY id DESC LIMIT 1");
  if (!st->step() || st->column_is_null(0)) return std::nullopt;
  const std::int64_t id = st->column_int(0);
  return detail::load_gain_set(*lease, id);
}

std::vector<GainSetActivation> Store::activation_history(int limit) const {
  validate::page_size("limit", limit, kMaxPageSize);
  auto lease = impl_->reads->acquire();
  auto st = lease->prepare(
      "SELECT id, COALESCE(gain_set_id, 0), activated_ns, actor, reason FROM gain_set_activations "
      "ORDER BY id DESC LIMIT ?");
  st->bind(1, static_cast<std::int64_t>(limit));
  std::vector<GainSetActivation> out;
  while (st->step()) {
    out.push_back({st->column_int(0), st->column_int(1), st->column_int(2), st->column_text(3), st->column_text(4)});
  }
  return out;
}

}  // namespace db
