#include "db/errors.hpp"
#include "db/sqlite.hpp"
#include "db/store.hpp"
#include "temp_db.hpp"

#include <gtest/gtest.h>

#include <climits>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace {

using nlohmann::json;

template <class E, class F>
std::string expect_throw_message(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return {};
  }
  ADD_FAILURE() << "no exception";
  return {};
}

db::GainSetQuery gain_set_query(std::optional<std::int64_t> model_id, int page_size = 50, std::string token = {}) {
  db::GainSetQuery q;
  q.model_id = model_id;
  q.page_size = page_size;
  q.page_token = std::move(token);
  return q;
}

db::GainSetInput lqr_on(std::int64_t model_id, bool stable = true) {
  db::GainSetInput g;
  g.model_id = model_id;
  g.name = "lqr-a";
  g.method = "lqr";
  g.inputs = {{"Q", json::array({1.0, 2.0})}, {"R", 0.1}};
  g.matrices = {{"K", json::array({json::array({1.5, -2.0})})}};
  g.closed_loop_poles = json::array({{{"re", -120.0}, {"im", 35.0}}});
  g.observer_poles = json::array({{{"re", -800.0}, {"im", 0.0}}});
  g.stable = stable;
  g.verdict = {{"spectral_radius", 0.93}};
  return g;
}

TEST(Models, VersionsCountPerNameAndKeepProvenance) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto a1 = store.create_model("rig", {{"m_kg", 2.5}}, {{"m_kg", "datasheet"}});
  const auto b1 = store.create_model("twin", {{"m_kg", 2.4}}, {});
  const auto a2 = store.create_model("rig", {{"m_kg", 2.6}}, {{"m_kg", "fit run 3"}}, a1.id);
  EXPECT_EQ(a1.version, 1);
  EXPECT_EQ(b1.version, 1);
  EXPECT_EQ(a2.version, 2);
  EXPECT_EQ(a2.parent_id, a1.id);
  EXPECT_EQ(store.get_model(a2.id).provenance["m_kg"], "fit run 3");
  EXPECT_EQ(store.latest_model("rig")->id, a2.id);
  EXPECT_EQ(store.latest_model()->id, a2.id);
  EXPECT_EQ(store.list_models("rig").size(), 2u);
  EXPECT_EQ(store.list_models().size(), 3u);
  EXPECT_FALSE(store.latest_model("other").has_value());
}

TEST(Models, BadInputNamesTheFieldAndWritesNothing) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  auto msg = expect_throw_message<db::InvalidArgument>(
      [&] { store.create_model("bad name!", {{"m_kg", 1}}, {}); });
  EXPECT_NE(msg.find("name"), std::string::npos) << msg;
  EXPECT_NE(msg.find("bad name!"), std::string::npos) << msg;
  msg = expect_throw_message<db::InvalidArgument>(
      [&] { store.create_model("rig", json::array({1, 2}), {}); });
  EXPECT_NE(msg.find("parameters"), std::string::npos) << msg;
  msg = expect_throw_message<db::InvalidArgument>(
      [&] { store.create_model("rig", {{"m_kg", 1}}, {}, 42); });
  EXPECT_NE(msg.find("parent_id 42"), std::string::npos) << msg;
  EXPECT_TRUE(store.list_models().empty());
  EXPECT_THROW(store.get_model(7), db::NotFound);
  EXPECT_THROW(store.update_model(7, json::object(), json::object()), db::NotFound);
}

TEST(Models, ImmutableOnceAGainSetOrRunUsesThem) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  auto m = store.create_model("rig", {{"m_kg", 2.5}}, {});
  // Unused: may still be corrected in place.
  m = store.update_model(m.id, {{"m_kg", 2.55}}, {{"m_kg", "scale"}});
  EXPECT_DOUBLE_EQ(m.parameters["m_kg"].get<double>(), 2.55);
  EXPECT_FALSE(m.in_use);

  store.create_gain_set(lqr_on(m.id));
  EXPECT_TRUE(store.get_model(m.id).in_use);
  auto msg = expect_throw_message<db::Conflict>(
      [&] { store.update_model(m.id, {{"m_kg", 9.0}}, {}); });
  EXPECT_NE(msg.find("model 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1 gain set"), std::string::npos) << msg;
  EXPECT_THROW(store.delete_model(m.id), db::Conflict);
  EXPECT_DOUBLE_EQ(store.get_model(m.id).parameters["m_kg"].get<double>(), 2.55);

  // A change is a new version: a new row; the old one stays as it was.
  const auto m2 = store.create_model("rig", {{"m_kg", 9.0}}, {}, m.id);
  EXPECT_NE(m2.id, m.id);
  EXPECT_DOUBLE_EQ(store.get_model(m.id).parameters["m_kg"].get<double>(), 2.55);

  // The schema refuses too, even for a writer that bypasses the store's checks.
  store.flush();
  db::sql::Connection raw(tmp.path().string(), false, 1000);
  EXPECT_THROW(raw.exec("UPDATE models SET parameters_json = '{}' WHERE id = 1"), db::Conflict);
  EXPECT_THROW(raw.exec("DELETE FROM models WHERE id = 1"), db::Conflict);
}

TEST(Models, UnusedModelCanBeDeleted) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto m = store.create_model("rig", {{"m_kg", 2.5}}, {});
  store.delete_model(m.id);
  EXPECT_THROW(store.get_model(m.id), db::NotFound);
}

TEST(GainSets, StoredWithPolesVerdictAndVersions) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto m = store.create_model("rig", {{"m_kg", 2.5}}, {});
  const auto g1 = store.create_gain_set(lqr_on(m.id));
  const auto g2 = store.create_gain_set(lqr_on(m.id));
  EXPECT_EQ(g1.version, 1);
  EXPECT_EQ(g2.version, 2);
  const auto g = store.get_gain_set(g1.id);
  EXPECT_EQ(g.method, "lqr");
  EXPECT_EQ(g.model_id, m.id);
  EXPECT_TRUE(g.stable);
  EXPECT_DOUBLE_EQ(g.matrices["K"][0][1].get<double>(), -2.0);
  EXPECT_DOUBLE_EQ(g.closed_loop_poles[0]["im"].get<double>(), 35.0);
  EXPECT_DOUBLE_EQ(g.verdict["spectral_radius"].get<double>(), 0.93);
  ASSERT_EQ(store.list_gain_sets().gain_sets.size(), 2u);
  EXPECT_EQ(store.list_gain_sets().gain_sets.front().id, g2.id);  // newest first
  EXPECT_EQ(store.list_gain_sets(gain_set_query(m.id + 100)).gain_sets.size(), 0u);
}

// Keyset pages: every gain set once, newest first, pages of the asked size; the model filter
// pages too; a token this store did not issue and an out-of-range page size are refused.
TEST(GainSets, ListPagesThroughEveryGainSetOnceNewestFirst) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto m1 = store.create_model("rig", {{"m_kg", 2.5}}, {});
  const auto m2 = store.create_model("rig", {{"m_kg", 2.6}}, {});
  std::vector<std::int64_t> on_m2;
  for (int i = 0; i < 25; ++i) {
    const auto g = store.create_gain_set(lqr_on(i % 3 == 0 ? m2.id : m1.id));
    if (i % 3 == 0) on_m2.push_back(g.id);
  }
  std::set<std::int64_t> seen;
  std::vector<std::size_t> page_sizes;
  std::int64_t last = INT64_MAX;
  std::string token;
  do {
    const auto page = store.list_gain_sets(gain_set_query({}, 10, token));
    page_sizes.push_back(page.gain_sets.size());
    for (const auto& g : page.gain_sets) {
      EXPECT_LT(g.id, last);
      last = g.id;
      EXPECT_TRUE(seen.insert(g.id).second);
    }
    token = page.next_page_token;
  } while (!token.empty());
  EXPECT_EQ(page_sizes, (std::vector<std::size_t>{10, 10, 5}));
  EXPECT_EQ(seen.size(), 25u);

  std::vector<std::int64_t> filtered;
  token.clear();
  do {
    const auto page = store.list_gain_sets(gain_set_query(m2.id, 4, token));
    for (const auto& g : page.gain_sets) {
      EXPECT_EQ(g.model_id, m2.id);
      filtered.insert(filtered.begin(), g.id);
    }
    token = page.next_page_token;
  } while (!token.empty());
  EXPECT_EQ(filtered, on_m2);  // i = 0, 3, ..., 24: 9 gain sets in 3 pages

  EXPECT_THROW(store.list_gain_sets(gain_set_query({}, 50, "garbage")), db::InvalidArgument);
  EXPECT_THROW(store.list_gain_sets(gain_set_query({}, 50, "r5")), db::InvalidArgument);  // a runs token
  EXPECT_THROW(store.list_gain_sets(gain_set_query({}, 0)), db::InvalidArgument);
  EXPECT_THROW(store.list_gain_sets(gain_set_query({}, db::kMaxPageSize + 1)), db::InvalidArgument);
}

TEST(GainSets, BadInputWritesNothing) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto m = store.create_model("rig", {{"m_kg", 2.5}}, {});
  auto g = lqr_on(999);
  auto msg = expect_throw_message<db::InvalidArgument>([&] { store.create_gain_set(g); });
  EXPECT_NE(msg.find("model_id 999"), std::string::npos) << msg;
  g = lqr_on(m.id);
  g.method = "LQR!";
  msg = expect_throw_message<db::InvalidArgument>([&] { store.create_gain_set(g); });
  EXPECT_NE(msg.find("method"), std::string::npos) << msg;
  g = lqr_on(m.id);
  g.closed_loop_poles = {{"re", 1}};
  msg = expect_throw_message<db::InvalidArgument>([&] { store.create_gain_set(g); });
  EXPECT_NE(msg.find("closed_loop_poles"), std::string::npos) << msg;
  EXPECT_TRUE(store.list_gain_sets().gain_sets.empty());
  EXPECT_FALSE(store.get_model(m.id).in_use);
}

TEST(GainSets, ImmutableOnceARunUsesThem) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto m = store.create_model("rig", {{"m_kg", 2.5}}, {});
  const auto g = store.create_gain_set(lqr_on(m.id));
  const auto spare = store.create_gain_set(lqr_on(m.id));
  db::RunStart start;
  start.kind = "liftup";
  start.gain_set_id = g.id;
  const auto run = store.begin_run(start);
  EXPECT_EQ(run.model_id, m.id);  // taken from the gain set
  EXPECT_TRUE(store.get_gain_set(g.id).in_use);
  EXPECT_THROW(store.delete_gain_set(g.id), db::Conflict);
  store.delete_gain_set(spare.id);
  EXPECT_THROW(store.get_gain_set(spare.id), db::NotFound);
  store.flush();
  db::sql::Connection raw(tmp.path().string(), false, 1000);
  EXPECT_THROW(raw.exec("UPDATE gain_sets SET stable = 0 WHERE id = 1"), db::Conflict);

  // A run naming a gain set designed on another model is refused.
  const auto other = store.create_model("twin", {{"m_kg", 2.4}}, {});
  start.model_id = other.id;
  const auto msg = expect_throw_message<db::InvalidArgument>([&] { store.begin_run(start); });
  EXPECT_NE(msg.find("designed on model"), std::string::npos) << msg;
}

TEST(GainSets, ActivationHistoryAndActiveMarker) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto m = store.create_model("rig", {{"m_kg", 2.5}}, {});
  const auto a = store.create_gain_set(lqr_on(m.id));
  const auto b = store.create_gain_set(lqr_on(m.id));
  const auto bad = store.create_gain_set(lqr_on(m.id, /*stable=*/false));
  EXPECT_FALSE(store.active_gain_set().has_value());
  store.activate_gain_set(a.id, "alice");
  store.activate_gain_set(b.id, "bob");
  store.activate_gain_set(a.id, "alice");
  EXPECT_EQ(store.active_gain_set()->id, a.id);
  EXPECT_TRUE(store.get_gain_set(a.id).active);
  EXPECT_FALSE(store.get_gain_set(b.id).active);
  const auto history = store.activation_history();
  ASSERT_EQ(history.size(), 3u);
  EXPECT_EQ(history[0].gain_set_id, a.id);
  EXPECT_EQ(history[1].gain_set_id, b.id);
  EXPECT_EQ(history[1].actor, "bob");
  EXPECT_THROW(store.activate_gain_set(bad.id, "alice"), db::Conflict);
  EXPECT_THROW(store.activate_gain_set(12345, "alice"), db::NotFound);
  EXPECT_THROW(store.activate_gain_set(a.id, ""), db::InvalidArgument);
  EXPECT_EQ(store.activation_history().size(), 3u);
  EXPECT_THROW(store.delete_gain_set(b.id), db::Conflict);  // it is in the history
}

TEST(GainSets, ClearingTheActiveGainSetLeavesNoneActiveAndRecordsWhy) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto m = store.create_model("rig", {{"m_kg", 2.5}}, {});
  const auto a = store.create_gain_set(lqr_on(m.id));
  store.activate_gain_set(a.id, "alice");
  const auto cleared = store.clear_active_gain_set("server", "unstable on the current model 2");
  EXPECT_EQ(cleared.gain_set_id, 0);
  EXPECT_FALSE(store.active_gain_set().has_value());
  EXPECT_FALSE(store.get_gain_set(a.id).active);
  const auto history = store.activation_history();
  ASSERT_EQ(history.size(), 2u);
  EXPECT_EQ(history[0].gain_set_id, 0);
  EXPECT_EQ(history[0].actor, "server");
  EXPECT_EQ(history[0].reason, "unstable on the current model 2");
  EXPECT_EQ(history[1].gain_set_id, a.id);
  EXPECT_EQ(history[1].reason, "");
  EXPECT_THROW(store.clear_active_gain_set("server", ""), db::InvalidArgument);
  store.activate_gain_set(a.id, "alice");
  EXPECT_EQ(store.active_gain_set()->id, a.id);
}

}  // namespace
