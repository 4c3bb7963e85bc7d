#include "rt/bus/ethercat/raw_socket_link.hpp"

#include <arpa/inet.h>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <poll.h>
#include <stdexcept>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include "rt/bus/ethercat/frame.hpp"

namespace rt::bus::ethercat {
namespace {
[[noreturn]] void fail(const std::string& interface_name, const char* what) {
  throw std::runtime_error("ethercat link on interface \"" + interface_name + "\": " + what + ": " +
                           std::strerror(errno));
}
}  // namespace

RawSocketLink::RawSocketLink(const std::string& interface_name, bool busy_poll)
    : interface_name_(interface_name), busy_poll_(busy_poll) {
  if (interface_name.empty() || interface_name.size() >= IFNAMSIZ) {
    throw std::runtime_error("ethercat link: interface name \"" + interface_name + "\" is empty or too long");
  }
  fd_ = ::socket(AF_PACKET, SOCK_RAW, htons(kEtherType));
  if (fd_ < 0) fail(interface_name, "socket(AF_PACKET) failed (needs CAP_NET_RAW)");
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, interface_name.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) {
    ::close(fd_);
    fail(interface_name, "no such interface");
  }
  ifindex_ = ifr.ifr_ifindex;
  if (::ioctl(fd_, SIOCGIFHWADDR, &ifr) == 0) std::memcpy(mac_.data(), ifr.ifr_hwaddr.sa_data, 6);
  sockaddr_ll addr{};
  addr.sll_family = AF_PACKET;
  addr.sll_protocol = htons(kEtherType);
  addr.sll_ifindex = ifindex_;
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
    ::close(fd_);
    fail(interface_name, "bind failed");
  }
  packet_mreq mreq{};
  mreq.mr_ifindex = ifindex_;
  mreq.mr_type = PACKET_MR_PROMISC;
  (void)::setsockopt(fd_, SOL_PACKET, PACKET_ADD_MEMBERSHIP, &mreq, sizeof mreq);  // best effort
  int one = 1;
  (void)::setsockopt(fd_, SOL_PACKET, PACKET_QDISC_BYPASS, &one, sizeof one);  // lower TX latency
  (void)::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
  timespec rt{};
  timespec mono{};
  clock_gettime(CLOCK_REALTIME, &rt);
  clock_gettime(CLOCK_MONOTONIC, &mono);
  realtime_minus_monotonic_ns_ = (static_cast<std::int64_t>(rt.tv_sec) - mono.tv_sec) * 1000000000LL + (rt.tv_nsec - mono.tv_nsec);
  // Drain anything queued before bind completed.
  std::array<std::uint8_t, kMaxFrameBytes> scratch;
  while (::recv(fd_, scratch.data(), scratch.size(), MSG_DONTWAIT) > 0) {
  }
}

RawSocketLink::~RawSocketLink() {
  if (fd_ >= 0) ::close(fd_);
}

SendResult RawSocketLink::send(std::span<const std::uint8_t> frame) {
  const ssize_t n = ::send(fd_, frame.data(), frame.size(), MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(frame.size())) return SendResult::ok;
  if (n < 0 && (errno == ENETDOWN || errno == ENXIO || errno == ENODEV)) return SendResult::link_down;
  return SendResult::error;
}

int RawSocketLink::receive(std::span<std::uint8_t> buffer, std::int64_t deadline_ns) {
  for (;;) {
    sockaddr_ll from{};
    iovec iov{buffer.data(), buffer.size()};
    alignas(cmsghdr) std::uint8_t control[64];
    msghdr msg{};
    msg.msg_name = &from;
    msg.msg_namelen = sizeof from;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT | MSG_TRUNC);
    if (n > 0) {
      if (from.sll_pkttype == PACKET_OUTGOING) continue;  // our own transmission
      if (static_cast<std::size_t>(n) > buffer.size()) continue;  // oversized: not one of ours
      last_rx_ns_ = -1;
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
          timespec ts{};
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          last_rx_ns_ = static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec - realtime_minus_monotonic_ns_;
        }
      }
      return static_cast<int>(n);
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      return (errno == ENETDOWN || errno == ENXIO || errno == ENODEV) ? -1 : 0;
    }
    const std::int64_t now = monotonic_ns();
    if (now >= deadline_ns) return 0;
    if (!busy_poll_) {
      pollfd pfd{fd_, POLLIN, 0};
      const std::int64_t wait_ns = deadline_ns - now;
      timespec ts{static_cast<time_t>(wait_ns / 1000000000LL), static_cast<long>(wait_ns % 1000000000LL)};
      (void)::ppoll(&pfd, 1, &ts, nullptr);
    }
  }
}

bool RawSocketLink::is_up() {
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, interface_name_.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd_, SIOCGIFFLAGS, &ifr) < 0) return false;
  return (ifr.ifr_flags & IFF_UP) && (ifr.ifr_flags & IFF_RUNNING);
}

}  // namespace rt::bus::ethercat
