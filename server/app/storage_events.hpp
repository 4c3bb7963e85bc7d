#pragma once
/// @file
/// The `storage` events the store writes itself, inside its own transactions (an eviction, a pin
/// or unpin, a recording stopped for lack of room), reach stream clients as every other event does:
/// `{"op": "event", "event": {...}}` once their transaction has committed.

namespace db {
class Store;
}
namespace server::stream {
class StreamHub;
}

namespace server::app {

/// While it lives, every `storage` event the store commits is broadcast on the hub. Construct it
/// after both, destroy it before either (the store's writer thread calls the hub).
class StorageEventRelay {
 public:
  StorageEventRelay(db::Store& store, stream::StreamHub& hub);
  ~StorageEventRelay();
  StorageEventRelay(const StorageEventRelay&) = delete;
  StorageEventRelay& operator=(const StorageEventRelay&) = delete;

 private:
  db::Store& store_;
};

}  // namespace server::app
