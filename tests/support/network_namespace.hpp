#pragma once
// For tests that run the rig over a veth pair: a private network namespace for this process, and
// the small file helpers those tests share. Header-only; nothing here runs in a realtime path.
#include <sched.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

namespace test_support {

inline std::string read_text_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline bool write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  return static_cast<bool>(out.flush());
}

/// Enters a network namespace of its own (call before any thread starts). As root the network
/// namespace alone, so the rig and the loop keep the right to SCHED_FIFO (a loaded 2-CPU machine
/// otherwise delays them by milliseconds); otherwise with a user namespace mapping this uid to root,
/// as `unshare -rn` (SCHED_FIFO is then refused, which the tools report). Returns "" or the kernel's
/// reason.
inline std::string enter_private_network_namespace() {
  const uid_t uid = ::geteuid();
  const gid_t gid = ::getegid();
  if (uid == 0 && ::unshare(CLONE_NEWNET) == 0) return "";
  if (::unshare(CLONE_NEWUSER | CLONE_NEWNET) != 0)
    return std::string("unshare(CLONE_NEWUSER | CLONE_NEWNET): ") + std::strerror(errno);
  if (!write_text_file("/proc/self/setgroups", "deny") ||
      !write_text_file("/proc/self/uid_map", "0 " + std::to_string(uid) + " 1\n") ||
      !write_text_file("/proc/self/gid_map", "0 " + std::to_string(gid) + " 1\n"))
    return "writing the user namespace's uid/gid map failed";
  return "";
}

}  // namespace test_support
