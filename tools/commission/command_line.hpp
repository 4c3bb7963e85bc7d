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
  std::string step = "design";           ///< model | design
  std::string method = "lqr";            ///< lqr | pole_placement
  std::optional<double> max_output_deviation_m;
  std::optional<double> max_input_a;
  std::optional<double> integral_weight;
  std::optional<double> integrator_gain_s;
  std::optional<double> observer_factor;
  std::optional<double> speed_rad_s;
  std::optional<std::string> placement_method;   ///< automatic | schur | robust
  std::vector<std::complex<double>> poles;       ///< empty = the paper's choice
  std::vector<std::complex<double>> observer_poles;
  std::vector<double> frequencies_hz;            ///< closed-loop frequency responses to add
  bool axial = true;                             ///< include the axial PID design
  bool help = false;
};

/// argv[1..argc) → Options. Throws UsageError.
Options parse_command_line(int argc, const char* const* argv);

/// "0.98", "0.97+0.01j", "0.97-0.01j", and "0.98*16" (repeat) separated by commas.
std::vector<std::complex<double>> parse_pole_list(const std::string& text, const std::string& option);

std::string usage();

}  // namespace commission
