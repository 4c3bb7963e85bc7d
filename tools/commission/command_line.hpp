#pragma once
/// @file
/// Options of the `commission` tool. Parsing never exits; it throws UsageError with a message that
/// names the option and the value, and main() turns that into exit status 2.

#include <complex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace commission {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Options {
  std::string config_dir = "config";
  std::string step = "design";           ///< model | design | liftup | rotate | identify | twin-frf
  int latency_cycles = 1;                ///< twin-frf: bus latency of the loop that sees the plant
  std::string method = "lqr";            ///< lqr | pole_placement
  std::optional<double> max_output_deviation_m;
  std::optional<double> max_input_a;
  std::optional<double> integral_weight;
  std::optional<double> integrator_gain_s;
  std::optional<double> observer_factor;
  std::optional<std::string> observer_method;    ///< kalman | pole_placement
  std::optional<double> observer_process_noise_a;
  std::optional<double> observer_sensor_noise_m;
  std::optional<double> speed_rad_s;
  std::optional<std::string> placement_method;   ///< automatic | schur | robust
  std::optional<std::string> observer_placement_method;  ///< automatic | schur | robust
  std::vector<std::complex<double>> poles;       ///< empty = the paper's choice
  std::vector<std::complex<double>> observer_poles;
  std::vector<double> frequencies_hz;            ///< closed-loop frequency responses to add
  bool axial = true;                             ///< include the axial PID design
  // steps liftup and rotate (virtual time on the realtime loop)
  std::string plant = "design";                  ///< liftup: design (step IV) | twin (step V)
  std::optional<std::string> rig_sim_path;       ///< the twin's truth; default <config>/rig-sim.json
  std::string profile = "step";                  ///< liftup: step | ramp
  std::optional<double> ramp_s;
  std::optional<double> duration_s;              ///< liftup: simulated time from the lift command
  std::vector<double> speeds_rpm{150.0, 300.0};  ///< rotate
  int revolutions = 10;                          ///< rotate: whole turns recorded per speed
  std::optional<double> hold_s;                  ///< rotate: levitating before the first speed
  std::string trace_path;                        ///< CSV of the traces (liftup) or recorded samples (rotate)
  std::optional<double> f_min_hz, f_max_hz;      ///< identify: band (default 1–750 Hz)
  std::optional<int> points;                     ///< identify: log-spaced points per input
  bool help = false;
};

/// argv[1..argc) → Options. Throws UsageError.
Options parse_command_line(int argc, const char* const* argv);

/// "0.98", "0.97+0.01j", "0.97-0.01j", and "0.98*16" (repeat) separated by commas.
std::vector<std::complex<double>> parse_pole_list(const std::string& text, const std::string& option);

std::string usage();

}  // namespace commission
