#include "rt/bus/ethercat/ethercat_bus.hpp"

#include <time.h>

#include <bit>
#include <cerrno>
#include <cstring>

#include "rt/bus/ethercat/cia402.hpp"

namespace rt::bus::ethercat {
namespace {
static_assert(std::endian::native == std::endian::little, "the process image is copied as little-endian bytes");
static_assert(sizeof(ProcessOutputs::drives) == kOutputImageBytes);
static_assert(sizeof(ProcessInputs::drives) == kDriveCount * sizeof(DriveInputs));

constexpr std::size_t kLrwDatagram = 0;
constexpr std::size_t kBrdDatagram = 1;
constexpr std::size_t kTagDatagram = 2;     // NOP carrying the frame's 32-bit sequence number
constexpr std::size_t kFixedDatagrams = 3;
constexpr auto relaxed = std::memory_order_relaxed;

void bump(std::atomic<std::uint64_t>& c) { c.fetch_add(1, relaxed); }

void sleep_until_ns(std::int64_t deadline_ns) {
  if (monotonic_ns() >= deadline_ns) return;
  const timespec at{static_cast<time_t>(deadline_ns / 1000000000LL), static_cast<long>(deadline_ns % 1000000000LL)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr) == EINTR) {
  }
}
}  // namespace

EthercatBus::EthercatBus(Link& link, const EthercatConfig& config, CycleTiming timing)
    : link_(link),
      config_(config),
      timing_(timing),
      receive_timeout_ns_(static_cast<std::int64_t>(timing == CycleTiming::lockstep ? config.frame_timeout_us
                                                                                    : config.receive_timeout_us) *
                          1000),
      master_(link, config),
      slave_count_(config.slaves.size()) {
  for (std::size_t p = 0; p < slave_count_ && p < kMaxSlaves; ++p) {
    const SlaveConfig& s = config.slaves[p];
    mappings_[p] = slave_mapping(s, config.logical_base);
    expected_lrw_wkc_ = static_cast<std::uint16_t>(expected_lrw_wkc_ + (s.input_bytes > 0 ? 1 : 0) + (s.output_bytes > 0 ? 2 : 0));
  }
}

BringUpResult EthercatBus::start() {
  BringUpResult result = master_.bring_up();
  started_ = result.ok;
  in_flight_ = false;
  recovering_ = false;
  return result;
}

FaultSnapshot EthercatBus::snapshot() const {
  FaultSnapshot s{};
  s.cycles = counters_.cycles.load(relaxed);
  s.frames_lost = counters_.frames_lost.load(relaxed);
  s.working_counter_low = counters_.working_counter_low.load(relaxed);
  s.slave_not_op = counters_.slave_not_op.load(relaxed);
  s.link_down = counters_.link_down.load(relaxed);
  s.drive_faults = counters_.drive_faults.load(relaxed);
  s.trips = counters_.trips.load(relaxed);
  s.recoveries = counters_.recoveries.load(relaxed);
  s.stale_frames = counters_.stale_frames.load(relaxed);
  s.consecutive_failures = counters_.consecutive_failures.load(relaxed);
  s.tripped = counters_.tripped.load(relaxed);
  s.last_lrw_wkc = counters_.last_lrw_wkc.load(relaxed);
  s.segment_al_state = counters_.segment_al_state.load(relaxed);
  s.last_round_trip_ns = counters_.last_round_trip_ns.load(relaxed);
  for (std::size_t p = 0; p < kMaxSlaves; ++p) {
    s.al_status[p] = counters_.al_status[p].load(relaxed);
    s.al_status_code[p] = counters_.al_status_code[p].load(relaxed);
  }
  return s;
}

EthercatBus::ReplyStatus EthercatBus::receive_reply() {
  const std::int64_t deadline = monotonic_ns() + receive_timeout_ns_;
  for (;;) {
    const int n = link_.receive(rx_, deadline);
    if (n < 0) return ReplyStatus::link_down;
    if (n == 0) return ReplyStatus::lost;
    if (FrameParser::parse(std::span<std::uint8_t>(rx_.data(), static_cast<std::size_t>(n)), reply_) != ParseError::ok) {
      bump(counters_.stale_frames);
      continue;
    }
    // The 7-bit index wraps every 128 frames; the NOP's 32-bit sequence number does not, so a reply
    // that was late by a multiple of 128 cycles is not mistaken for the current one.
    if (reply_.datagrams[0].index != in_flight_index_ || reply_.count < kFixedDatagrams ||
        reply_.datagrams[kTagDatagram].command != Command::nop || reply_.datagrams[kTagDatagram].address != in_flight_sequence_) {
      bump(counters_.stale_frames);
      continue;
    }
    const std::int64_t stamped = link_.last_receive_timestamp_ns();
    counters_.last_round_trip_ns.store((stamped > 0 ? stamped : monotonic_ns()) - in_flight_sent_ns_, relaxed);
    return ReplyStatus::ok;
  }
}

BusStatus EthercatBus::evaluate_reply(ProcessInputs& inputs) {
  const std::size_t status_first = kFixedDatagrams + recovery_action_datagrams_;
  if (reply_.count < status_first + status_datagrams_ ||
      reply_.datagrams[kLrwDatagram].command != Command::lrw ||
      reply_.datagrams[kLrwDatagram].length != kLogicalImageBytes ||
      reply_.datagrams[kBrdDatagram].command != Command::brd || reply_.datagrams[kBrdDatagram].length != 2) {
    bump(counters_.frames_lost);  // not the frame we sent: treat as lost
    return BusStatus::frame_lost;
  }
  const Datagram& lrw = reply_.datagrams[kLrwDatagram];
  const Datagram& brd = reply_.datagrams[kBrdDatagram];
  const std::uint16_t wkc = lrw.wkc();
  counters_.last_lrw_wkc.store(wkc, relaxed);
  const bool lrw_complete = wkc == expected_lrw_wkc_;
  if (lrw_complete) {
    const std::uint8_t* in = lrw.data + kOutputImageBytes;
    std::memcpy(inputs.drives.data(), in, sizeof(inputs.drives));
    std::memcpy(&inputs.sensors, in + sizeof(inputs.drives), sizeof(SensorInputs));
    for (std::size_t k = 0; k < kDriveCount; ++k) {
      const bool fault = cia402::decode(inputs.drives[k].statusword) == cia402::State::fault;
      if (fault && !drive_fault_[k]) bump(counters_.drive_faults);
      drive_fault_[k] = fault;
    }
  }
  for (std::size_t i = 0; i < status_datagrams_; ++i) {
    const Datagram& d = reply_.datagrams[status_first + i];
    if (d.length != 6 || d.wkc() != 1) {
      slave_status_[i] = 0;  // unknown this cycle: no action next cycle
      continue;
    }
    slave_status_[i] = get_u16(d.data);
    counters_.al_status[i].store(slave_status_[i], relaxed);
    const std::uint16_t code = get_u16(d.data + 4);
    if (code != 0) counters_.al_status_code[i].store(code, relaxed);
  }
  if (status_datagrams_ > 0) recovery_states_known_ = true;

  const std::uint16_t ored_state = get_u16(brd.data);
  counters_.segment_al_state.store(ored_state, relaxed);
  const bool all_present = brd.wkc() == slave_count_;
  const bool all_op = all_present && (ored_state & 0x1F) == static_cast<std::uint16_t>(AlState::op);
  if (all_present && !all_op) {
    bump(counters_.slave_not_op);
    if (!recovering_) {
      recovering_ = true;
      recovery_states_known_ = false;
    }
    return BusStatus::slave_not_op;
  }
  if (!all_present || !lrw_complete) {
    bump(counters_.working_counter_low);
    return BusStatus::working_counter_low;
  }
  if (recovering_) {
    recovering_ = false;
    recovery_states_known_ = false;
    bump(counters_.recoveries);
  }
  return BusStatus::ok;
}

void EthercatBus::add_recovery_datagrams() {
  if (recovery_states_known_) {
    for (std::size_t p = 0; p < slave_count_; ++p) {
      const std::uint16_t s = slave_status_[p];
      const auto station = static_cast<std::uint16_t>(kFirstStationAddress + p);
      std::uint8_t control[2];
      if (s == 0) continue;  // unknown
      if (s & kAlErrorFlag) {
        put_u16(control, static_cast<std::uint16_t>((s & 0x0F) | kAlErrorFlag));
        builder_.add(Command::fpwr, in_flight_index_, station, reg::al_control, 2, control);
        ++recovery_action_datagrams_;
        continue;
      }
      switch (static_cast<AlState>(s & 0x0F)) {
        case AlState::init:
          put_u16(control, static_cast<std::uint16_t>(AlState::pre_op));
          builder_.add(Command::fpwr, in_flight_index_, station, reg::al_control, 2, control);
          ++recovery_action_datagrams_;
          break;
        case AlState::pre_op:
          builder_.add(Command::fpwr, in_flight_index_, station, reg::fmmu_base, 32, mappings_[p].fmmus.data());
          builder_.add(Command::fpwr, in_flight_index_, station, static_cast<std::uint16_t>(reg::sm_base + 16), 16,
                       mappings_[p].sync_managers.data());
          put_u16(control, static_cast<std::uint16_t>(AlState::safe_op));
          builder_.add(Command::fpwr, in_flight_index_, station, reg::al_control, 2, control);
          recovery_action_datagrams_ += 3;
          break;
        case AlState::safe_op:
          put_u16(control, static_cast<std::uint16_t>(AlState::op));
          builder_.add(Command::fpwr, in_flight_index_, station, reg::al_control, 2, control);
          ++recovery_action_datagrams_;
          break;
        default:
          break;
      }
    }
  }
  for (std::size_t p = 0; p < slave_count_; ++p) {
    const auto station = static_cast<std::uint16_t>(kFirstStationAddress + p);
    builder_.add(Command::fprd, in_flight_index_, station, reg::al_status, 6);
  }
  status_datagrams_ = slave_count_;
}

bool EthercatBus::send_frame(const ProcessOutputs& outputs) {
  in_flight_index_ = static_cast<std::uint8_t>(cyclic_index_++ & 0x7F);
  recovery_action_datagrams_ = 0;
  status_datagrams_ = 0;
  builder_.begin(kBroadcastMac, link_.mac());
  std::uint8_t* image = builder_.add(Command::lrw, in_flight_index_, config_.logical_base,
                                     static_cast<std::uint16_t>(kLogicalImageBytes));
  std::memcpy(image, outputs.drives.data(), kOutputImageBytes);
  builder_.add(Command::brd, in_flight_index_, 0, reg::al_status, 2);
  builder_.add(Command::nop, in_flight_index_, ++in_flight_sequence_, 0);
  if (recovering_) add_recovery_datagrams();
  const std::span<const std::uint8_t> frame = builder_.finish();
  in_flight_sent_ns_ = monotonic_ns();
  const SendResult sent = link_.send(frame);
  in_flight_ = sent == SendResult::ok;
  last_send_link_down_ = sent == SendResult::link_down;
  return sent != SendResult::link_down;
}

BusStatus EthercatBus::exchange(const ProcessOutputs& outputs, ProcessInputs& inputs) {
  if (!started_) return BusStatus::slave_not_op;
  bump(counters_.cycles);
  const std::int64_t began_ns = monotonic_ns();
  const bool waits_for_reply = in_flight_;
  BusStatus status = BusStatus::ok;
  if (in_flight_) {
    switch (receive_reply()) {
      case ReplyStatus::ok:
        status = evaluate_reply(inputs);
        break;
      case ReplyStatus::lost:
        status = BusStatus::frame_lost;
        bump(counters_.frames_lost);
        break;
      case ReplyStatus::link_down:
        status = BusStatus::link_down;
        break;
    }
    in_flight_ = false;
  } else if (last_send_link_down_) {
    status = BusStatus::link_down;  // nothing in flight because the link was down last cycle
  }

  const bool tripped_before = counters_.tripped.load(relaxed);
  const bool commanded_safe = [&] {
    for (const DriveOutputs& d : outputs.drives) {
      if ((d.controlword & 0x8F) == controlword::enable_operation) return false;
    }
    return true;
  }();
  if (tripped_before) {
    // Safe state: zero current; the loop's controlword passes only when it cannot energise the
    // drive (so a fault reset or shutdown still reaches it), otherwise "disable voltage".
    for (std::size_t k = 0; k < kDriveCount; ++k) {
      const std::uint16_t cw = outputs.drives[k].controlword;
      safe_outputs_.drives[k].controlword =
          (cw & 0x8F) == controlword::enable_operation ? controlword::disable_voltage : cw;
      safe_outputs_.drives[k].current_ref_a_ma = 0;
      safe_outputs_.drives[k].current_ref_b_ma = 0;
    }
  }
  if (!send_frame(tripped_before ? safe_outputs_ : outputs)) status = BusStatus::link_down;
  if (status == BusStatus::link_down) bump(counters_.link_down);

  // A drive's fault word is not a bus failure: the frame passed, and what a faulted drive means
  // (trip, or stop only the torque) is the loop's per-drive policy. Only the bus's own faults count.
  const bool failed = status != BusStatus::ok;
  const std::uint32_t consecutive = failed ? counters_.consecutive_failures.load(relaxed) + 1 : 0;
  counters_.consecutive_failures.store(consecutive, relaxed);
  if (!tripped_before && consecutive >= config_.consecutive_failures_to_trip) {
    counters_.tripped.store(true, relaxed);
    bump(counters_.trips);
  } else if (tripped_before && !failed) {
    if (commanded_safe || clear_trip_requested_.exchange(false, relaxed)) counters_.tripped.store(false, relaxed);
  }
  // Lockstep: a cycle is one round trip. With the link down there is nothing to wait for, so the
  // exchange itself keeps the cycle rate (the loop's clock is virtual and would otherwise race), on
  // absolute deadlines so that sleeps which overshoot do not slow the outage's cycles down; a
  // schedule more than 10 ms behind (a stall) restarts from now rather than bursting to catch up.
  if (timing_ == CycleTiming::lockstep && !link_.virtual_time() &&
      (!waits_for_reply || status == BusStatus::link_down)) {
    const std::int64_t cycle_ns = static_cast<std::int64_t>(config_.cycle_us) * 1000;
    if (!pacing_ || pace_deadline_ns_ < began_ns - 10'000'000) pace_deadline_ns_ = began_ns;
    pacing_ = true;
    pace_deadline_ns_ += cycle_ns;
    sleep_until_ns(pace_deadline_ns_);
  } else {
    pacing_ = false;
  }
  return status;
}

}  // namespace rt::bus::ethercat
