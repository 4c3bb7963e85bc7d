// The store's own storage events (server/app/storage_events.*): broadcast on the stream as
// `{"op": "event"}` messages once committed, and no longer once the relay is gone.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <unistd.h>
#include <vector>

#include <nlohmann/json.hpp>

#include "db/store.hpp"
#include "server/app/storage_events.hpp"
#include "server/stream/stream_hub.hpp"

namespace {

using nlohmann::json;

class TextClient : public server::stream::StreamClient {
 public:
  bool try_send(std::shared_ptr<const std::string> m, bool binary) override {
    std::lock_guard lock(mutex_);
    if (!binary) texts_.push_back(json::parse(*m));
    return true;
  }
  std::size_t queued_bytes() const override { return 0; }
  std::vector<json> events() {
    std::lock_guard lock(mutex_);
    std::vector<json> out;
    for (const auto& t : texts_)
      if (t.value("op", "") == "event") out.push_back(t["event"]);
    return out;
  }

 private:
  std::mutex mutex_;
  std::vector<json> texts_;
};

std::int64_t ended_run(db::Store& store) {
  db::RunStart start;
  start.kind = "liftup";
  start.channels = {{"x_d_m", "m"}};
  start.sample_rate_hz = 20000.0;
  const auto run = store.begin_run(start);
  db::ChunkInput chunk;
  chunk.t0_ns = run.started_ns;
  chunk.count = 2000;
  chunk.data.assign(2000, 1e-6f);
  store.append_chunk(run.id, chunk);
  store.finish_run(run.id, "completed");
  return run.id;
}

TEST(StorageEvents, PinsAndEvictionsReachTheStreamOnceCommitted) {
  const auto dir = std::filesystem::temp_directory_path() / ("bc_storage_events_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    db::Store store(dir / "store.sqlite");
    server::stream::StreamHub hub({20000.0, 0.02, 1 << 20, "test"});
    auto client = std::make_shared<TextClient>();
    hub.on_open(client, {"v", "viewer"});
    const auto first = ended_run(store);
    {
      server::app::StorageEventRelay relay(store, hub);
      store.pin_run(first, "alice");
      // A budget of one run: the next run's chunk evicts the oldest unpinned one.
      store.unpin_run(first, "alice");
      store.set_storage_limits(store.get_run(first).sample_bytes, 0);
      const auto second = ended_run(store);
      store.flush();
      const auto events = client->events();
      ASSERT_EQ(events.size(), 3u) << json(events).dump();
      EXPECT_EQ(events[0]["kind"], "storage");
      EXPECT_EQ(events[0]["details"]["action"], "pinned");
      EXPECT_EQ(events[0]["actor"], "alice");
      EXPECT_EQ(events[0]["run_id"], first);
      EXPECT_EQ(events[1]["details"]["action"], "unpinned");
      EXPECT_EQ(events[2]["details"]["action"], "samples_evicted");
      EXPECT_EQ(events[2]["run_id"], first);
      EXPECT_EQ(events[2]["actor"], "server");
      EXPECT_TRUE(events[2]["time"].is_string());
      EXPECT_EQ(store.get_run(first).samples, "summary");
      store.pin_run(second, "alice");
      store.flush();
      EXPECT_EQ(client->events().size(), 4u);
    }
    store.log_event({"storage", "bob", std::nullopt, {{"action", "test"}}, std::nullopt});
    store.flush();
    EXPECT_EQ(client->events().size(), 4u) << "nothing once the relay is gone";
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
