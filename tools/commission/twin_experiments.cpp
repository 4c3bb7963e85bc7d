#include "tools/commission/twin_experiments.hpp"

#include <cmath>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include "rt/bus/design_model/design_model_bus.hpp"
#include "rt/bus/sim/sim_bus.hpp"
#include "rt/loop/cycle_clock.hpp"
#include "rt/loop/machine_loop_config.hpp"
#include "rt/loop/rig_loop.hpp"
#include "tools/commission/rotation_metrics.hpp"

namespace commission {

using nlohmann::json;

namespace {

rt::loop::LiftupRequirements requirements_for(const rt::model::MachineParameters& machine) {
  rt::loop::LiftupRequirements r;
  r.max_peak_current_a = machine.drive_current_limit_a;
  return r;
}

const char* end_name(std::size_t e) { return e == 0 ? "D" : "ND"; }

json complex_json(std::complex<double> z) { return json::array({z.real(), z.imag()}); }

/// The realtime loop on one bus, driven cycle by cycle in virtual time; samples are drained every
/// cycle and handed to `sink` (nullptr: dropped).
class VirtualLoop {
 public:
  VirtualLoop(const rt::loop::LoopConfig& config, rt::bus::Bus& bus) : loop_(small_rings(config), bus), clock_(config.sample_time_s) {
    clock_.start();
  }
  rt::loop::RigLoop& loop() { return loop_; }

  template <class Sink>
  void run_cycles(long cycles, Sink&& sink) {
    rt::telemetry::Sample s;
    for (long k = 0; k < cycles; ++k) {
      loop_.cycle(clock_.wait_next());
      while (loop_.telemetry().try_pop(s)) sink(s);
    }
  }
  void run_s(double seconds) { run_cycles(cycles_in(seconds), [](const rt::telemetry::Sample&) {}); }
  long cycles_in(double seconds) const { return std::lround(seconds / loop_.config().sample_time_s); }

  /// Sends a command and runs one cycle; the loop's reason when refused ("" when accepted).
  std::string send(const rt::loop::Command& command) {
    loop_.commands().try_push(command);
    run_s(loop_.config().sample_time_s);
    rt::loop::CommandResult r;
    std::string reason = "no answer from the loop";
    while (loop_.results().try_pop(r)) reason = r.accepted ? "" : (r.reason ? r.reason : "refused");
    return reason;
  }

 private:
  static rt::loop::LoopConfig small_rings(rt::loop::LoopConfig c) {
    c.telemetry_capacity = 1024;  // drained every cycle
    return c;
  }
  rt::loop::RigLoop loop_;
  rt::loop::VirtualClock clock_;
};

json end_rotation_json(const EndRotationMetrics& m, std::size_t e) {
  return {{"end", end_name(e)},
          {"sync_amplitude_m", m.sync_amplitude_m},
          {"position_1x_m", {{"x", complex_json(m.position_1x_m[0])}, {"y", complex_json(m.position_1x_m[1])}}},
          {"orbit_peak_m", m.orbit_peak_m},
          {"position_rms_m", {{"x", m.position_rms_m[0]}, {"y", m.position_rms_m[1]}}},
          {"position_half_peak_to_peak_m",
           {{"x", m.position_half_peak_to_peak_m[0]}, {"y", m.position_half_peak_to_peak_m[1]}}},
          {"current_1x_amplitude_a", m.current_1x_amplitude_a},
          {"current_1x_a", {{"x", complex_json(m.current_1x_a[0])}, {"y", complex_json(m.current_1x_a[1])}}},
          {"mean_current_a", m.mean_current_a},
          {"rms_current_a", m.rms_current_a}};
}

void write_sample_row(std::ofstream& out, double speed_rpm, const rt::telemetry::Sample& s) {
  out << speed_rpm << ',' << s.time_s << ',' << s.rotor_angle_rad << ',' << s.speed_rad_s;
  for (double p : s.position_m) out << ',' << p;
  for (const auto& end : s.current_meas_dq_a) out << ',' << end[0] << ',' << end[1];
  out << ',' << s.torque_current_ref_q_a << '\n';
}

}  // namespace

rt::loop::LiftupResult run_liftup_on(LiftupPlant plant, const rt::model::MachineParameters& machine,
                                     const rt::twin::RigSimParameters& rig, const ControllerUnderTest& controller,
                                     const rt::loop::LiftupOptions& options) {
  const rt::loop::LoopConfig config = rt::loop::loop_config_for(machine);
  if (plant == LiftupPlant::twin) {
    rt::bus::sim::SimBus bus(rig);
    return rt::loop::run_liftup(bus, config, controller.radial, controller.axial, options, requirements_for(machine));
  }
  rt::bus::DesignModelBusConfig bus_config;
  bus_config.machine = machine;
  bus_config.frame = config.frame;
  rt::bus::DesignModelBus bus(bus_config);
  return rt::loop::run_liftup(bus, config, controller.radial, controller.axial, options, requirements_for(machine));
}

json liftup_json(const rt::loop::LiftupResult& r) {
  json ends = json::array();
  for (std::size_t e = 0; e < 2; ++e) {
    const auto& m = r.ends[e];
    ends.push_back({{"end", end_name(e)},
                    {"overshoot_m", m.overshoot_m},
                    {"settling_time_s", m.settling_time_s},
                    {"peak_current_a", m.peak_current_a},
                    {"steady_rms_current_a", m.steady_rms_current_a},
                    {"final_error_m", m.final_error_m}});
  }
  return {{"pass", r.pass},
          {"failures", r.failures},
          {"reached_levitation", r.reached_levitation},
          {"final_state", rt::control::to_string(r.final_state)},
          {"trip_cause", rt::control::to_string(r.trip_cause)},
          {"simulated_time_s", r.simulated_time_s},
          {"ends", ends}};
}

void write_liftup_csv(const std::string& path, const rt::loop::LiftupTraces& tr) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << "time_s,x_d_m,y_d_m,x_nd_m,y_nd_m,i_meas_d_d_a,i_meas_q_d_a,i_meas_d_nd_a,i_meas_q_nd_a,"
         "i_ref_d_d_a,i_ref_q_d_a,i_ref_d_nd_a,i_ref_q_nd_a,state\n";
  out.precision(9);
  for (std::size_t k = 0; k < tr.time_s.size(); ++k) {
    out << tr.time_s[k];
    for (const auto& p : tr.position_m) out << ',' << p[k];
    for (const auto& end : tr.current_dq_a) out << ',' << end[0][k] << ',' << end[1][k];
    for (const auto& end : tr.current_ref_dq_a) out << ',' << end[0][k] << ',' << end[1][k];
    out << ',' << rt::control::to_string(static_cast<rt::control::RigState>(tr.state[k])) << '\n';
  }
  if (!out) throw std::runtime_error("cannot write " + path);
}

json run_rotation(const rt::model::MachineParameters& machine, const rt::twin::RigSimParameters& rig,
                  const ControllerUnderTest& controller, const RotationOptions& options) {
  const rt::loop::LoopConfig config = rt::loop::loop_config_for(machine);
  rt::bus::sim::SimBus bus(rig);
  VirtualLoop run(config, bus);
  rt::loop::RigLoop& loop = run.loop();
  json out;
  const rt::control::GainCheck check = loop.load_initial_gains(controller.radial, controller.axial, 1);
  if (!check.ok) throw std::invalid_argument(std::string("gain set rejected: ") + check.reason);

  std::ofstream trace;
  if (!options.trace_path.empty()) {
    trace.open(options.trace_path);
    if (!trace) throw std::runtime_error("cannot write " + options.trace_path);
    trace.precision(9);
    trace << "speed_rpm,time_s,rotor_angle_rad,speed_rad_s,x_d_m,y_d_m,x_nd_m,y_nd_m,"
             "i_meas_d_d_a,i_meas_q_d_a,i_meas_d_nd_a,i_meas_q_nd_a,i_ref_torque_q_a\n";
  }
  auto failed = [&](const std::string& why) {
    const auto snap = loop.snapshot();
    out["status"] = "failed";
    out["detail"] = why;
    out["final_state"] = rt::control::to_string(snap.state);
    out["trip_cause"] = rt::control::to_string(snap.last_trip_cause);
    return out;
  };

  run.run_s(0.01);
  rt::loop::Command lift;
  lift.type = rt::loop::CommandType::lift;
  if (const std::string why = run.send(lift); !why.empty()) return failed("lift refused: " + why);
  for (double t = 0.0; t < 1.0 && loop.state() != rt::control::RigState::levitating; t += 0.005) run.run_s(0.005);
  if (loop.state() != rt::control::RigState::levitating) return failed("did not reach levitating within 1 s");
  run.run_s(options.hold_s);

  json speeds = json::array();
  for (double rpm : options.speeds_rpm) {
    const double omega = rpm * 2.0 * std::numbers::pi / 60.0;
    rt::loop::Command rotate;
    rotate.type = rt::loop::CommandType::rotate;
    rotate.speed_rad_s = omega;
    if (const std::string why = run.send(rotate); !why.empty()) return failed("rotate refused: " + why);
    // settle: the measured speed within the band for settle_s without a break
    long steady = 0, waited = 0;
    const long need = run.cycles_in(options.settle_s), limit = run.cycles_in(options.timeout_s);
    while (steady < need) {
      if (waited++ > limit) return failed("speed did not settle at " + std::to_string(rpm) + " r/min");
      run.run_cycles(1, [&](const rt::telemetry::Sample& s) {
        steady = std::abs(s.speed_rad_s - omega) < options.settle_fraction * omega ? steady + 1 : 0;
      });
      if (loop.state() != rt::control::RigState::rotating) return failed("rig left rotating while settling");
    }
    std::vector<rt::telemetry::Sample> samples;
    double turned = 0.0, previous = 0.0;
    bool first = true;
    const double goal = 2.0 * std::numbers::pi * options.revolutions;
    while (turned < goal) {
      if (waited++ > 2 * limit) return failed("turns not completed at " + std::to_string(rpm) + " r/min");
      run.run_cycles(1, [&](const rt::telemetry::Sample& s) {
        if (!first) turned += std::abs(std::remainder(s.rotor_angle_rad - previous, 2.0 * std::numbers::pi));
        first = false;
        previous = s.rotor_angle_rad;
        if (turned < goal) samples.push_back(s);
      });
      if (loop.state() != rt::control::RigState::rotating) return failed("rig left rotating while recording");
    }
    if (trace.is_open())
      for (const auto& s : samples) write_sample_row(trace, rpm, s);
    const RotationMetrics m = rotation_metrics(samples, config.frame);
    json ends = json::array();
    double rms_sum = 0.0;
    for (std::size_t e = 0; e < 2; ++e) {
      ends.push_back(end_rotation_json(m.ends[e], e));
      rms_sum += m.ends[e].position_rms_m[0] + m.ends[e].position_rms_m[1];
    }
    speeds.push_back({{"speed_rpm", rpm},
                      {"measured_speed_rpm", m.mean_speed_rad_s * 60.0 / (2.0 * std::numbers::pi)},
                      {"revolutions", m.revolutions},
                      {"samples", m.samples},
                      {"mean_position_rms_m", rms_sum / 4.0},
                      {"ends", ends}});
  }
  rt::loop::Command stop;
  stop.type = rt::loop::CommandType::stop_rotation;
  run.send(stop);
  out["status"] = "completed";
  out["speeds"] = speeds;
  return out;
}

}  // namespace commission
