#include "db/read_pool.hpp"

#include "db/errors.hpp"

namespace db {

ReadPool::ReadPool(std::string path, int max_connections, int busy_timeout_ms,
                   std::int64_t mmap_bytes)
    : path_(std::move(path)),
      max_connections_(max_connections),
      busy_timeout_ms_(busy_timeout_ms),
      mmap_bytes_(mmap_bytes) {
  if (max_connections_ < 1) {
    throw InvalidArgument("read_connections must be >= 1, got " + std::to_string(max_connections));
  }
}

ReadPool::Lease ReadPool::acquire() {
  std::unique_lock lock(mutex_);
  cv_.wait(lock, [&] { return !idle_.empty() || open_ < max_connections_; });
  if (!idle_.empty()) {
    auto c = std::move(idle_.back());
    idle_.pop_back();
    return Lease(*this, std::move(c));
  }
  ++open_;
  lock.unlock();
  try {
    return Lease(*this, std::make_unique<sql::Connection>(path_, /*read_only=*/true,
                                                          busy_timeout_ms_, mmap_bytes_));
  } catch (...) {
    std::lock_guard relock(mutex_);
    --open_;
    cv_.notify_one();
    throw;
  }
}

void ReadPool::give_back(std::unique_ptr<sql::Connection> c) {
  std::lock_guard lock(mutex_);
  if (c) {
    idle_.push_back(std::move(c));
  } else {
    --open_;
  }
  cv_.notify_one();
}

}  // namespace db
