// Access tokens: only SHA-256 hex digests are stored, never the token itself.
#include "db/store_impl.hpp"
#include "db/validate.hpp"

#include <algorithm>
#include <cctype>

namespace db {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return s;
}

TokenRecord read_token(sql::Statement& st) {
  return {st.column_int(0), st.column_text(1), st.column_text(2), st.column_text(3),
          st.column_int(4)};
}

}  // namespace

TokenRecord Store::add_token(const std::string& name, const std::string& role,
                             const std::string& hash_hex) {
  validate::identifier("name", name);
  validate::one_of("role", role, kTokenRoles);
  validate::sha256_hex("hash", hash_hex);
  const std::string hash = lower(hash_hex);
  return impl_->writer->call([&](sql::Connection& c) {
    {
      auto st = c.prepare("SELECT 1 FROM tokens WHERE name = ?");
      st->bind(1, std::string_view(name));
      if (st->step()) throw Conflict("token name " + validate::quote(name) + " already exists");
    }
    {
      auto st = c.prepare("SELECT 1 FROM tokens WHERE hash_hex = ?");
      st->bind(1, std::string_view(hash));
      if (st->step()) throw Conflict("a token with this hash already exists");
    }
    auto st = c.prepare("INSERT INTO tokens(name, role, hash_hex, created_ns) VALUES (?, ?, ?, ?)");
    st->bind(1, std::string_view(name));
    st->bind(2, std::string_view(role));
    st->bind(3, std::string_view(hash));
    const std::int64_t created = now_ns();
    st->bind(4, created);
    st->exec();
    return TokenRecord{c.last_insert_rowid(), name, role, hash, created};
  });
}

std::optional<TokenRecord> Store::find_token_by_hash(const std::string& hash_hex) const {
  validate::sha256_hex("hash", hash_hex);
  auto lease = impl_->reads->acquire();
  auto st = lease->prepare(
      "SELECT id, name, role, hash_hex, created_ns FROM tokens WHERE hash_hex = ?");
  st->bind(1, std::string_view(lower(hash_hex)));
  if (!st->step()) return std::nullopt;
  return read_token(*st);
}

std::vector<TokenRecord> Store::list_tokens() const {
  auto lease = impl_->reads->acquire();
  auto st = lease->prepare("SELECT id, name, role, hash_hex, created_ns FROM tokens ORDER BY id");
  std::vector<TokenRecord> out;
  while (st->step()) out.push_back(read_token(*st));
  return out;
}

void Store::delete_token(const std::string& name) {
  validate::identifier("name", name);
  impl_->writer->call([&](sql::Connection& c) {
    auto st = c.prepare("DELETE FROM tokens WHERE name = ?");
    st->bind(1, std::string_view(name));
    st->exec();
    if (c.changes() == 0) throw NotFound("token " + validate::quote(name) + " does not exist");
  });
}

}  // namespace db
