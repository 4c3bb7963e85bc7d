#include "server/app/storage_events.hpp"

#include "db/store.hpp"
#include "server/app/app_context.hpp"
#include "server/stream/stream_hub.hpp"

namespace server::app {

StorageEventRelay::StorageEventRelay(db::Store& store, stream::StreamHub& hub) : store_(store) {
  store_.set_storage_event_observer([&hub](const db::EventRecord& e) {
    hub.broadcast(event_message(e.kind, e.actor, e.details, e.run_id, e.t_ns));
  });
}

StorageEventRelay::~StorageEventRelay() {
  try {
    store_.set_storage_event_observer({});
  } catch (...) {
    // A store that can no longer run a task has no writer thread left to call the hub either.
  }
}

}  // namespace server::app
