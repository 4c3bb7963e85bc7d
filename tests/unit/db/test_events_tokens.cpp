#include "db/errors.hpp"
#include "db/store.hpp"
#include "temp_db.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace {

using nlohmann::json;

const std::string kHashA = "9f86d081884c7d659a2feaa0c55ad015a3bf4f1b2b0b822cd15d6c15b0f00a08";
const std::string kHashB = "60303AE22B998861BCE3B28F33EEC1BE758A213C86C93C076DBE9F558C11C752";

TEST(Events, LoggedListedFilteredAndPaged) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  db::RunStart s;
  s.kind = "liftup";
  const auto run = store.begin_run(s);
  for (int i = 0; i < 7; ++i) {
    db::EventInput e;
    e.kind = i % 2 == 0 ? "state_change" : "command";
    e.actor = i % 2 == 0 ? "loop" : "alice (operator)";
    e.details = {{"i", i}};
    if (i == 3) e.run_id = run.id;
    store.log_event(e);
  }
  db::EventQuery q;
  q.page_size = 3;
  auto page = store.list_events(q);
  ASSERT_EQ(page.events.size(), 3u);
  EXPECT_EQ(page.events[0].details["i"], 6);  // newest first
  q.page_token = page.next_page_token;
  page = store.list_events(q);
  EXPECT_EQ(page.events[0].details["i"], 3);
  EXPECT_EQ(page.events[0].run_id, run.id);
  EXPECT_EQ(page.events[0].actor, "alice (operator)");
  q = {};
  q.kind = "command";
  EXPECT_EQ(store.list_events(q).events.size(), 3u);
  q = {};
  q.run_id = run.id;
  EXPECT_EQ(store.list_events(q).events.size(), 1u);

  db::EventInput bad;
  bad.kind = "gossip";
  bad.actor = "x";
  EXPECT_THROW(store.log_event(bad), db::InvalidArgument);
  bad.kind = "auth";
  bad.actor = "";
  EXPECT_THROW(store.log_event(bad), db::InvalidArgument);
  bad.actor = "x";
  bad.run_id = 404;
  EXPECT_THROW(store.log_event(bad), db::InvalidArgument);
  bad.run_id.reset();
  bad.details = json::array();
  EXPECT_THROW(store.log_event(bad), db::InvalidArgument);
  EXPECT_EQ(store.list_events({}).events.size(), 7u);
}

TEST(Counters, TouchdownCountPersists) {
  db_test::TempDb tmp;
  {
    db::Store store(tmp.path());
    EXPECT_EQ(store.touchdown_count(), 0);
    EXPECT_EQ(store.increment_touchdown_count(), 1);
    EXPECT_EQ(store.increment_touchdown_count(), 2);
  }
  db::Store store(tmp.path());
  EXPECT_EQ(store.touchdown_count(), 2);
}

TEST(Tokens, StoredByHashOnlyAndLookedUp) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto a = store.add_token("viewer-1", "viewer", kHashA);
  store.add_token("op", "operator", kHashB);
  EXPECT_EQ(a.hash_hex, kHashA);
  const auto found = store.find_token_by_hash(
      "60303ae22b998861bce3b28f33eec1be758a213c86c93c076dbe9f558c11c752");
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->name, "op");
  EXPECT_EQ(found->role, "operator");
  EXPECT_FALSE(store.find_token_by_hash(std::string(64, '0')).has_value());
  EXPECT_EQ(store.list_tokens().size(), 2u);

  EXPECT_THROW(store.add_token("viewer-1", "viewer", std::string(64, 'a')), db::Conflict);
  EXPECT_THROW(store.add_token("other", "viewer", kHashA), db::Conflict);
  EXPECT_THROW(store.add_token("x", "admin", std::string(64, 'b')), db::InvalidArgument);
  EXPECT_THROW(store.add_token("x", "viewer", "secret-token"), db::InvalidArgument);
  EXPECT_THROW(store.add_token("x", "viewer", std::string(64, 'g')), db::InvalidArgument);
  EXPECT_THROW(store.find_token_by_hash("abc"), db::InvalidArgument);
  EXPECT_EQ(store.list_tokens().size(), 2u);
  store.delete_token("viewer-1");
  EXPECT_FALSE(store.find_token_by_hash(kHashA).has_value());
  EXPECT_THROW(store.delete_token("viewer-1"), db::NotFound);
}

TEST(Recovery, RunLeftRunningIsAbortedWithItsDataKept) {
  db_test::TempDb tmp;
  std::int64_t run_id = 0;
  std::vector<float> data(2 * 500);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<float>(i) * 0.25f;
  {
    db::Store store(tmp.path());
    db::RunStart s;
    s.kind = "liftup";
    s.channels = {{"x_D", "m"}, {"y_D", "m"}};
    s.sample_rate_hz = 20000.0;
    s.started_ns = 1000;
    run_id = store.begin_run(s).id;
    for (int k = 0; k < 3; ++k) {
      db::ChunkInput c;
      c.first_sample = 500 * k;
      c.t0_ns = 1000 + 500 * k * 50000;
      c.count = 500;
      c.data = data;
      store.append_chunk(run_id, c);
    }
    // Store closed without finishing the run: as if the process had died after the commit.
  }
  db::Store store(tmp.path());
  EXPECT_EQ(store.recovered_run_ids(), std::vector<std::int64_t>{run_id});
  const auto run = store.get_run(run_id);
  EXPECT_EQ(run.status, "aborted");
  EXPECT_EQ(run.ended_ns, 1000 + 1499 * 50000);  // the last stored sample
  EXPECT_NE(run.status_detail.find("interrupted"), std::string::npos);
  const auto chunks = store.read_chunks(run_id);
  ASSERT_EQ(chunks.size(), 3u);
  for (const auto& c : chunks) {
    EXPECT_EQ(std::memcmp(c.data.data(), data.data(), data.size() * 4), 0);
  }
  db::EventQuery q;
  q.kind = "recovery";
  const auto events = store.list_events(q);
  ASSERT_EQ(events.events.size(), 1u);
  EXPECT_EQ(events.events[0].run_id, run_id);
  EXPECT_EQ(events.events[0].details["chunks_kept"], 3);
  // A second open finds nothing more to recover.
  EXPECT_TRUE(db::Store(tmp.path()).recovered_run_ids().empty());
}

}  // namespace
