#pragma once
// Process set-up shared by the two tools: realtime scheduling, memory locking, signal handling.
#include <atomic>
#include <cstdint>
#include <string>

namespace ecat_tools {
/// Tries SCHED_FIFO at `priority` (0 = leave the policy alone) and mlockall(MCL_CURRENT) (call it
/// after allocating); returns a description
/// of what was granted (unprivileged namespaces usually refuse both, which is reported, not fatal).
std::string try_realtime(int priority);
/// Set by SIGINT/SIGTERM.
extern std::atomic<bool> g_stop;
void install_stop_handlers();
/// Absolute sleep on CLOCK_MONOTONIC until `deadline_ns - spin_ns`, then spins to the deadline.
void sleep_until(std::int64_t deadline_ns, std::int64_t spin_ns);
}  // namespace ecat_tools
