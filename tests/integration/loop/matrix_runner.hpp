#pragma once
// Runs fault-matrix cells against one rig (a Harness: the twin over SimBus, or ecat-virtual-rig over
// veth) with the realtime loop cycled on the test thread: bring the rig to the cell's state, inject
// the fault, watch the reaction the document states, then recover the way the document says, all
// without restarting anything. One harness serves a whole state's column, so the column costs one
// lift-up where the faults leave the rotor up.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "rt/loop/rig_loop.hpp"
#include "tests/integration/loop/fault_matrix.hpp"

namespace fault_matrix {

/// A rig the runner can cycle and break.
class Harness {
 public:
  virtual ~Harness() = default;
  virtual rt::loop::RigLoop& loop() = 0;
  /// One loop cycle.
  virtual void cycle() = 0;
  /// Starts the fault (a lasting one, link down, until `end`).
  virtual void inject(const Fault& fault) = 0;
  virtual void end(const Fault& fault) = 0;
  /// The host stalls the loop for `fault.seconds` before the next cycle.
  virtual void stall(const Fault& fault) = 0;
  /// Bus counters for failure messages.
  virtual std::string describe() { return ""; }
  /// The loop runs to deadlines it can miss (false in lockstep: cycles back to back, none to miss).
  virtual bool has_deadlines() const { return true; }
};

/// A small sine on x_D while identifying (what a stepped sine adds, at a fixed frequency).
class SineExcitation final : public rt::loop::ExcitationHook {
 public:
  void add(const rt::loop::ExcitationContext& c, rt::control::RadialVector& radial_a, double&) noexcept override {
    radial_a(0) += 0.2 * std::sin(2.0 * 3.14159265358979323846 * 87.0 * c.time_s);
  }
};

class MatrixRunner {
 public:
  static constexpr double kRotationSpeedRadS = 20.0;

  explicit MatrixRunner(Harness& harness) : h_(harness) { h_.loop().set_excitation(&excitation_); }

  double dt() { return h_.loop().config().sample_time_s; }
  rt::loop::RuntimeSnapshot snap() { return h_.loop().snapshot(); }
  rt::control::RigState state() { return h_.loop().state(); }

  /// Runs `seconds` of loop time, watching the rotor and collecting events.
  void run_s(double seconds) {
    const long n = std::lround(seconds / dt());
    for (long k = 0; k < n; ++k) one_cycle();
  }
  bool run_until(rt::control::RigState wanted, double max_s) {
    const long n = std::lround(max_s / dt());
    for (long k = 0; k < n && state() != wanted; ++k) one_cycle();
    return state() == wanted;
  }

  /// Sends a command and cycles until the loop answered; true if accepted (the reason in *why).
  bool send(rt::loop::CommandType type, double speed_rad_s = 0.0, std::string* why = nullptr) {
    rt::loop::Command c;
    c.type = type;
    c.speed_rad_s = speed_rad_s;
    c.sequence = ++sequence_;
    if (!h_.loop().commands().try_push(c)) return false;
    for (int k = 0; k < 100; ++k) {
      one_cycle();
      rt::loop::CommandResult r;
      while (h_.loop().results().try_pop(r)) {
        if (r.sequence != c.sequence) continue;
        if (why) *why = r.reason ? r.reason : "";
        return r.accepted;
      }
    }
    return false;
  }

  /// Brings the rig to `target` from wherever it is, through landed (a trip puts a floating rotor
  /// down fastest; the twin does not mind).
  void bring_to(State target) {
    using rt::control::RigState;
    const RigState now = state();
    const bool drive_faulted = any_drive_faulted();
    if (!drive_faulted && now == rig_state(target) && target != State::lifting) return;
    if (now != RigState::landed && now != RigState::tripped) send(rt::loop::CommandType::trip);
    if (state() == RigState::tripped || any_drive_faulted()) {
      run_s(0.05);
      ASSERT_TRUE(send(rt::loop::CommandType::reset)) << h_.describe();
      run_s(0.01);
    }
    ASSERT_EQ(state(), RigState::landed);
    ASSERT_FALSE(any_drive_faulted());
    run_s(0.03);  // the rotor at rest on the backup bearings
    if (target == State::landed) return;
    ASSERT_TRUE(send(rt::loop::CommandType::lift)) << h_.describe();
    if (target == State::lifting) {
      run_s(0.005);  // mid-flight, currents saturated
      ASSERT_EQ(state(), RigState::lifting);
      return;
    }
    ASSERT_TRUE(run_until(RigState::levitating, 1.0)) << "lift-up: " << h_.describe();
    run_s(0.03);
    if (target == State::rotating) {
      ASSERT_TRUE(send(rt::loop::CommandType::rotate, kRotationSpeedRadS));
      for (int k = 0; k < 200 && snap().speed_rad_s < 0.9 * kRotationSpeedRadS; ++k) run_s(0.005);
      ASSERT_GT(snap().speed_rad_s, 0.9 * kRotationSpeedRadS);
    } else if (target == State::identifying) {
      ASSERT_TRUE(send(rt::loop::CommandType::identify_begin));
      run_s(0.02);
    }
  }

  /// One cell: the rig is in `s`; inject `row.fault`, check the reaction and the recovery.
  void check(const Row& row, State s) {
    const Reaction expect = row.cells[static_cast<std::size_t>(s)];
    SCOPED_TRACE(std::string("cell '") + row.name + "' x " + to_string(s));
    bring_to(s);
    if (::testing::Test::HasFatalFailure()) return;
    const rt::loop::RuntimeSnapshot before = snap();
    const double speed_before = before.speed_rad_s;
    reset_watch();
    const Fault& f = row.fault;
    double observe_s = 0.15;
    if (f.kind == Fault::Kind::host_stall) {
      h_.stall(f);
    } else if (f.kind == Fault::Kind::link_down) {
      h_.inject(f);
      run_s(f.seconds);
      h_.end(f);
      observe_s = 0.05;
    } else {
      h_.inject(f);
    }
    if (s == State::lifting && expect.rotor_stays()) {
      EXPECT_TRUE(run_until(rt::control::RigState::levitating, 1.0)) << "the lift-up went on: " << h_.describe();
    }
    run_s(observe_s);
    const rt::loop::RuntimeSnapshot after = snap();

    using K = Reaction::Kind;
    if (expect.kind != K::trip) {
      EXPECT_EQ(after.trips, before.trips) << "no trip expected; tripped with "
                                           << rt::control::to_string(after.last_trip_cause) << ", " << h_.describe();
      EXPECT_EQ(after.touchdowns, before.touchdowns) << "the rotor touched down";
      EXPECT_EQ(state(), rig_state(s == State::lifting ? State::levitating : s));
      if (s != State::landed && s != State::lifting) {
        EXPECT_LT(max_radius_m_, 0.5 * h_.loop().config().supervisor.clearance_m) << "rotor displaced";
      }
    }
    if (f.is_bus_fault() && s != State::landed && expect.kind != K::trip) {
      EXPECT_GT(bus_error_cycles_, 0) << "the bus fault never showed in the loop";
    }

    const auto d = static_cast<std::size_t>(f.drive);
    switch (expect.kind) {
      case K::counted:
        if (f.kind == Fault::Kind::host_stall) {
          if (h_.has_deadlines()) {
            EXPECT_GT(after.overruns, before.overruns);
          }
        } else if (f.is_bus_fault()) {
          EXPECT_GT(bus_error_cycles_, 0);
        }
        break;
      case K::no_effect:
      case K::ridden_through:
        break;
      case K::recorded: {
        EXPECT_TRUE(saw_event(rt::loop::EventKind::drive_fault, f.drive)) << "no drive_fault event";
        EXPECT_NE(after.drive_error_codes[d], 0) << "the snapshot shows no error code";
        recover_recorded(f, s);
        break;
      }
      case K::torque_off: {
        EXPECT_TRUE(saw_event(rt::loop::EventKind::torque_off, rt::bus::DriveIndex::torque_d)) << "no torque_off event";
        EXPECT_TRUE(after.coasting);
        EXPECT_EQ(torque_ref_after_off_a_, 0.0) << "torque still commanded";
        EXPECT_GT(after.speed_rad_s, 0.8 * speed_before) << "coasting, not braked";
        EXPECT_LT(after.speed_rad_s, speed_before + 0.5) << "no torque: the speed does not rise";
        recover_torque(f);
        break;
      }
      case K::trip: {
        EXPECT_EQ(state(), rt::control::RigState::tripped);
        EXPECT_EQ(after.trips, before.trips + 1);
        EXPECT_STREQ(rt::control::to_string(after.last_trip_cause), rt::control::to_string(expect.cause))
            << h_.describe();
        EXPECT_TRUE(saw_trip_event(expect.cause)) << "no trip event with the cause";
        if (f.kind == Fault::Kind::drive_fault || f.kind == Fault::Kind::overcurrent) {
          EXPECT_EQ(after.last_trip_drive, static_cast<std::uint8_t>(f.drive)) << "the trip names the drive";
        }
        recover_from_trip();
        break;
      }
    }
  }

 private:
  static rt::control::RigState rig_state(State s) {
    using rt::control::RigState;
    switch (s) {
      case State::landed: return RigState::landed;
      case State::lifting: return RigState::lifting;
      case State::levitating: return RigState::levitating;
      case State::rotating: return RigState::rotating;
      case State::identifying: return RigState::identifying;
    }
    return RigState::landed;
  }

  bool any_drive_faulted() {
    for (auto c : snap().drive_error_codes)
      if (c != 0) return true;
    return false;
  }

  void one_cycle() {
    h_.cycle();
    const rt::telemetry::Sample& s = h_.loop().last_sample();
    for (int e = 0; e < 2; ++e)
      max_radius_m_ = std::max(max_radius_m_, std::hypot(s.position_m[2 * e], s.position_m[2 * e + 1]));
    if (s.flags & rt::telemetry::flag::bus_error) ++bus_error_cycles_;
    if (seen_torque_off_) torque_ref_after_off_a_ = std::max(torque_ref_after_off_a_, std::abs(s.torque_current_ref_q_a));
    rt::loop::Event e;
    while (h_.loop().events().try_pop(e)) {
      events_.push_back(e);
      if (e.kind == rt::loop::EventKind::torque_off) seen_torque_off_ = true;
    }
    rt::telemetry::Sample drop;
    while (h_.loop().telemetry().try_pop(drop)) {
    }
  }

  void reset_watch() {
    max_radius_m_ = 0.0;
    bus_error_cycles_ = 0;
    torque_ref_after_off_a_ = 0.0;
    seen_torque_off_ = false;
    events_.clear();
  }

  bool saw_event(rt::loop::EventKind kind, rt::bus::DriveIndex drive) const {
    for (const auto& e : events_)
      if (e.kind == kind && e.drive == static_cast<std::uint8_t>(drive)) return true;
    return false;
  }
  bool saw_trip_event(rt::control::TripCause cause) const {
    for (const auto& e : events_)
      if (e.kind == rt::loop::EventKind::trip && e.cause == cause) return true;
    return false;
  }

  /// Trip → reset → a new lift-up reaches levitating: recovered without a restart.
  void recover_from_trip() {
    run_s(0.05);  // the bus back to OP after a link outage
    EXPECT_TRUE(send(rt::loop::CommandType::reset)) << h_.describe();
    run_s(0.02);
    EXPECT_EQ(state(), rt::control::RigState::landed);
    EXPECT_TRUE(send(rt::loop::CommandType::lift)) << h_.describe();
    EXPECT_TRUE(run_until(rt::control::RigState::levitating, 1.0)) << "no lift-up after the reset: " << h_.describe();
  }

  /// A drive fault that did not trip: what needs the drive is refused, a reset clears it.
  void recover_recorded(const Fault& f, State s) {
    std::string why;
    if (rt::bus::carries_rotor(f.drive) && s == State::landed) {
      EXPECT_FALSE(send(rt::loop::CommandType::lift, 0.0, &why)) << "lift-up with a faulted drive";
      EXPECT_NE(why.find("in fault"), std::string::npos) << why;
    }
    if (f.drive == rt::bus::DriveIndex::torque_d && s == State::levitating) {
      EXPECT_FALSE(send(rt::loop::CommandType::rotate, kRotationSpeedRadS, &why)) << "rotation with a faulted drive";
      EXPECT_NE(why.find("in fault"), std::string::npos) << why;
    }
    EXPECT_TRUE(send(rt::loop::CommandType::reset, 0.0, &why)) << why;
    run_s(0.01);
    EXPECT_EQ(snap().drive_error_codes[static_cast<std::size_t>(f.drive)], 0) << "the fault reset did not clear it";
    EXPECT_EQ(state(), rig_state(s == State::lifting ? State::levitating : s)) << "the reset changed the state";
  }

  /// Torque off while rotating: reset the drive, rotate again, the torque comes back.
  void recover_torque(const Fault& f) {
    std::string why;
    if (f.kind == Fault::Kind::drive_fault) {
      EXPECT_NE(snap().drive_error_codes[static_cast<std::size_t>(f.drive)], 0);
    }
    if (snap().drive_error_codes[static_cast<std::size_t>(rt::bus::DriveIndex::torque_d)] != 0) {
      EXPECT_FALSE(send(rt::loop::CommandType::rotate, kRotationSpeedRadS, &why));
      EXPECT_TRUE(send(rt::loop::CommandType::reset, 0.0, &why)) << why;
      run_s(0.01);
    }
    EXPECT_TRUE(send(rt::loop::CommandType::rotate, kRotationSpeedRadS, &why)) << why;
    run_s(0.05);
    EXPECT_FALSE(snap().coasting);
    EXPECT_GT(std::abs(h_.loop().last_sample().torque_current_ref_q_a), 0.0) << "the speed loop did not resume";
  }

  Harness& h_;
  SineExcitation excitation_;
  std::uint64_t sequence_ = 0;
  double max_radius_m_ = 0.0;
  long bus_error_cycles_ = 0;
  double torque_ref_after_off_a_ = 0.0;
  bool seen_torque_off_ = false;
  std::vector<rt::loop::Event> events_;
};

}  // namespace fault_matrix
