// Models: versioned per lineage name, immutable once a gain set or run refers to them.
#include "db/store_impl.hpp"
#include "db/validate.hpp"

namespace db {
namespace {

constexpr const char* kModelColumns =
    "SELECT m.id, m.name, m.version, m.parent_id, m.parameters_json, m.provenance_json, "
    "m.created_ns, (EXISTS(SELECT 1 FROM gain_sets g WHERE g.model_id = m.id) OR "
    "EXISTS(SELECT 1 FROM runs r WHERE r.model_id = m.id)) FROM models m ";

ModelRecord read_model(sql::Statement& st) {
  ModelRecord m;
  m.id = st.column_int(0);
  m.name = st.column_text(1);
  m.version = st.column_int(2);
  m.parent_id = st.column_optional_int(3);
  m.parameters = parse_json(st.column_text(4));
  m.provenance = parse_json(st.column_text(5));
  m.created_ns = st.column_int(6);
  m.in_use = st.column_int(7) != 0;
  return m;
}

// Provenance may be omitted (null): it is then an empty object.
nlohmann::json checked_provenance(const nlohmann::json& parameters,
                                  const nlohmann::json& provenance) {
  validate::json_object("parameters", parameters);
  const nlohmann::json p = provenance.is_null() ? nlohmann::json::object() : provenance;
  validate::json_object("provenance", p);
  return p;
}

// The message says who uses the model, so the operator knows why and what to do instead.
void require_unused_model(sql::Connection& c, const ModelRecord& m, const char* action) {
  if (!m.in_use) return;
  std::int64_t gain_sets = 0;
  std::int64_t runs = 0;
  {
    auto st = c.prepare("SELECT COUNT(*) FROM gain_sets WHERE model_id = ?");
    st->bind(1, m.id);
    st->step();
    gain_sets = st->column_int(0);
  }
  {
    auto st = c.prepare("SELECT COUNT(*) FROM runs WHERE model_id = ?");
    st->bind(1, m.id);
    st->step();
    runs = st->column_int(0);
  }
  throw Conflict("model " + std::to_string(m.id) + " (" + m.name + " v" +
                 std::to_string(m.version) + ") cannot be " + action + ": it is used by " +
                 std::to_string(gain_sets) + " gain set(s) and " + std::to_string(runs) +
                 " run(s) and is immutable; store a new version instead");
}

}  // namespace

namespace detail {
ModelRecord load_model(sql::Connection& c, std::int64_t id) {
  auto st = c.prepare(std::string(kModelColumns) + "WHERE m.id = ?");
  st->bind(1, id);
  if (!st->step()) throw NotFound("model " + std::to_string(id) + " does not exist");
  return read_model(*st);
}
}  // namespace detail

ModelRecord Store::create_model(const std::string& name, const nlohmann::json& parameters,
                                const nlohmann::json& provenance,
                                std::optional<std::int64_t> parent_id) {
  validate::identifier("name", name);
  const std::string provenance_text = json_text(checked_provenance(parameters, provenance));
  const std::string params_text = json_text(parameters);
  return impl_->writer->call([&](sql::Connection& c) {
    detail::require_reference(c, "models", "parent_id", parent_id);
    auto st = c.prepare(
        "INSERT INTO models(name, version, parent_id, parameters_json, provenance_json, "
        "created_ns) VALUES (?1, (SELECT COALESCE(MAX(version), 0) + 1 FROM models WHERE "
        "name = ?1), ?2, ?3, ?4, ?5)");
    st->bind(1, std::string_view(name));
    st->bind(2, parent_id);
    st->bind(3, std::string_view(params_text));
    st->bind(4, std::string_view(provenance_text));
    st->bind(5, now_ns());
    st->exec();
    return detail::load_model(c, c.last_insert_rowid());
  });
}

ModelRecord Store::update_model(std::int64_t id, const nlohmann::json& parameters,
                                const nlohmann::json& provenance) {
  const std::string provenance_text = json_text(checked_provenance(parameters, provenance));
  const std::string params_text = json_text(parameters);
  return impl_->writer->call([&](sql::Connection& c) {
    const ModelRecord m = detail::load_model(c, id);
    require_unused_model(c, m, "updated");
    auto st = c.prepare("UPDATE models SET parameters_json = ?, provenance_json = ? WHERE id = ?");
    st->bind(1, std::string_view(params_text));
    st->bind(2, std::string_view(provenance_text));
    st->bind(3, id);
    st->exec();
    return detail::load_model(c, id);
  });
}

void Store::delete_model(std::int64_t id) {
  impl_->writer->call([&](sql::Connection& c) {
    const ModelRecord m = detail::load_model(c, id);
    require_unused_model(c, m, "deleted");
    auto children = c.prepare("SELECT COUNT(*) FROM models WHERE parent_id = ?");
    children->bind(1, id);
    children->step();
    if (children->column_int(0) > 0) {
      throw Conflict("model " + std::to_string(id) + " cannot be deleted: " +
                     std::to_string(children->column_int(0)) + " later version(s) derive from it");
    }
    auto st = c.prepare("DELETE FROM models WHERE id = ?");
    st->bind(1, id);
    st->exec();
  });
}

ModelRecord Store::get_model(std::int64_t id) const {
  auto lease = impl_->reads->acquire();
  return detail::load_model(*lease, id);
}

std::optional<ModelRecord> Store::latest_model(const std::string& name) const {
  if (!name.empty()) validate::identifier("name", name);
  auto lease = impl_->reads->acquire();
  auto st = lease->prepare(std::string(kModelColumns) +
                           "WHERE (?1 = '' OR m.name = ?1) ORDER BY m.id DESC LIMIT 1");
  st->bind(1, std::string_view(name));
  if (!st->step()) return std::nullopt;
  return read_model(*st);
}

std::vector<ModelRecord> Store::list_models(const std::string& name) const {
  if (!name.empty()) validate::identifier("name", name);
  auto lease = impl_->reads->acquire();
  auto st = lease->prepare(std::string(kModelColumns) +
                           "WHERE (?1 = '' OR m.name = ?1) ORDER BY m.id DESC");
  st->bind(1, std::string_view(name));
  std::vector<ModelRecord> out;
  while (st->step()) out.push_back(read_model(*st));
  return out;
}

}  // namespace db
