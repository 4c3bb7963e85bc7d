#include "tools/commission/command_line.hpp"

#include <cmath>
#include <cstdlib>
#include <initializer_list>
#include <sstream>

namespace commission {
namespace {

double parse_double(const std::string& text, const std::string& option) {
  if (text.empty()) throw UsageError(option + ": empty value");
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(value)) {
    throw UsageError(option + " '" + text + "': not a finite number");
  }
  return value;
}

std::complex<double> parse_complex(const std::string& text, const std::string& option) {
  // a, a+bj, a-bj
  if (!text.empty() && (text.back() == 'j' || text.back() == 'i')) {
    const std::string body = text.substr(0, text.size() - 1);
    const std::size_t split = body.find_first_of("+-", 1);
    if (split == std::string::npos) return {0.0, parse_double(body, option)};
    // skip an exponent sign such as 1e-3
    std::size_t position = split;
    while (position != std::string::npos && (body[position - 1] == 'e' || body[position - 1] == 'E')) {
      position = body.find_first_of("+-", position + 1);
    }
    if (position == std::string::npos) throw UsageError(option + " '" + text + "': not a complex number a+bj");
    return {parse_double(body.substr(0, position), option), parse_double(body.substr(position), option)};
  }
  return {parse_double(text, option), 0.0};
}

std::vector<double> parse_number_list(const std::string& text, const std::string& option) {
  std::vector<double> values;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) values.push_back(parse_double(item, option));
  if (values.empty()) throw UsageError(option + ": empty list");
  return values;
}

std::string one_of(const std::string& value, const std::string& option, std::initializer_list<const char*> allowed) {
  std::string names;
  for (const char* a : allowed) {
    if (value == a) return value;
    names += (names.empty() ? "" : ", ") + std::string(a);
  }
  throw UsageError(option + " '" + value + "': must be one of " + names);
}

double positive(double value, const std::string& option) {
  if (!(value > 0.0)) throw UsageError(option + " '" + std::to_string(value) + "': must be > 0");
  return value;
}

}  // namespace

std::vector<std::complex<double>> parse_pole_list(const std::string& text, const std::string& option) {
  std::vector<std::complex<double>> poles;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    if (item.empty()) throw UsageError(option + " '" + text + "': empty entry");
    int repeat = 1;
    const std::size_t star = item.find('*');
    if (star != std::string::npos) {
      const double count = parse_double(item.substr(star + 1), option);
      if (count < 1 || count > 1000 || count != std::floor(count)) {
        throw UsageError(option + " '" + item + "': repeat count must be an integer in [1, 1000]");
      }
      repeat = static_cast<int>(count);
      item = item.substr(0, star);
    }
    const auto pole = parse_complex(item, option);
    for (int i = 0; i < repeat; ++i) poles.push_back(pole);
  }
  if (poles.empty()) throw UsageError(option + ": empty pole list");
  return poles;
}

std::string usage() {
  return "usage: commission [--config DIR] [--step model|design|liftup|rotate|identify|twin-frf] [--method lqr|pole_placement]\n"
         "                  [--m-n METRES] [--u-max AMPS] [--integral-weight W] [--integrator-gain G]\n"
         "                  [--poles LIST] [--observer-poles LIST] [--observer-factor F]\n"
         "                  [--observer-method kalman|pole_placement] [--observer-process-noise AMPS]\n"
         "                  [--observer-sensor-noise METRES] [--placement automatic|schur|robust]\n"
         "                  [--observer-placement automatic|schur|robust]\n"
         "                  [--speed RAD_PER_S] [--frequencies HZ,HZ,...] [--no-axial]\n"
         "  liftup:          [--plant design|twin] [--profile step|ramp] [--ramp-s S] [--duration S]\n"
         "  rotate:          [--speeds-rpm RPM,RPM,...] [--revolutions N] [--hold S]\n"
         "  identify:        [--f-min HZ] [--f-max HZ] [--points N] [--hold S]\n"
         "  twin-frf:        [--frequencies HZ,HZ,...] [--latency-cycles L]\n"
         "  on the twin:     [--rig-sim FILE] [--trace CSV] (trace: liftup, rotate)\n"
         "Prints the model (step I) or a radial + axial design (steps II-III) as JSON; liftup runs that\n"
         "design's lift-up from the backup bearings on the design model (step IV) or on the digital twin\n"
         "(step V), rotate lifts it on the twin and rotates at each speed (paper 5.2), identify lifts it and\n"
         "runs the stepped sine on the four radial inputs (step VI, Fig. 12), all in virtual time on the\n"
         "realtime loop (bit-identical runs); twin-frf prints the twin's linearised radial plant at the\n"
         "frequencies, as a loop with bus latency L (default 1) sees it (the truth an identification on\n"
         "the twin is judged against). The twin is FILE, default DIR/rig-sim.json.\n"
         "LIST: comma-separated z-plane poles: 0.98, 0.97+0.01j, 0.97-0.01j, 0.98*16 (repeat).\n"
         "Without --poles, pole_placement uses the paper's choice: all 16 at exp(-sqrt(K_x/m) T_s).\n"
         "Exit status: 0 ok, 1 configuration or design error, 2 bad options.\n";
}

Options parse_command_line(int argc, const char* const* argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string option = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw UsageError(option + ": missing value");
      return argv[++i];
    };
    if (option == "--help" || option == "-h") {
      options.help = true;
    } else if (option == "--config") {
      options.config_dir = value();
    } else if (option == "--step") {
      options.step = one_of(value(), option, {"model", "design", "liftup", "rotate", "identify", "twin-frf"});
    } else if (option == "--latency-cycles") {
      const double l = parse_double(value(), option);
      if (l < 1 || l > 5 || l != std::floor(l)) throw UsageError("--latency-cycles: must be an integer in [1, 5]");
      options.latency_cycles = static_cast<int>(l);
    } else if (option == "--method") {
      options.method = value();
      if (options.method != "lqr" && options.method != "pole_placement") {
        throw UsageError("--method '" + options.method + "': must be lqr or pole_placement");
      }
    } else if (option == "--m-n") {
      options.max_output_deviation_m = parse_double(value(), option);
    } else if (option == "--u-max") {
      options.max_input_a = parse_double(value(), option);
    } else if (option == "--integral-weight") {
      options.integral_weight = parse_double(value(), option);
    } else if (option == "--integrator-gain") {
      options.integrator_gain_s = parse_double(value(), option);
    } else if (option == "--observer-factor") {
      options.observer_factor = parse_double(value(), option);
    } else if (option == "--observer-method") {
      options.observer_method = one_of(value(), option, {"kalman", "pole_placement"});
    } else if (option == "--observer-process-noise") {
      options.observer_process_noise_a = parse_double(value(), option);
    } else if (option == "--observer-sensor-noise") {
      options.observer_sensor_noise_m = parse_double(value(), option);
    } else if (option == "--plant") {
      options.plant = one_of(value(), option, {"design", "twin"});
    } else if (option == "--rig-sim") {
      options.rig_sim_path = value();
    } else if (option == "--profile") {
      options.profile = one_of(value(), option, {"step", "ramp"});
    } else if (option == "--ramp-s") {
      options.ramp_s = positive(parse_double(value(), option), option);
    } else if (option == "--duration") {
      options.duration_s = positive(parse_double(value(), option), option);
    } else if (option == "--speeds-rpm") {
      options.speeds_rpm = parse_number_list(value(), option);
      for (double rpm : options.speeds_rpm) positive(rpm, option);
    } else if (option == "--revolutions") {
      const double n = parse_double(value(), option);
      if (n < 1 || n > 1000 || n != std::floor(n)) throw UsageError(option + ": must be a whole number in [1, 1000]");
      options.revolutions = static_cast<int>(n);
    } else if (option == "--hold") {
      options.hold_s = parse_double(value(), option);
      if (*options.hold_s < 0.0) throw UsageError(option + ": must be >= 0");
    } else if (option == "--f-min") {
      options.f_min_hz = positive(parse_double(value(), option), option);
    } else if (option == "--f-max") {
      options.f_max_hz = positive(parse_double(value(), option), option);
    } else if (option == "--points") {
      const double n = parse_double(value(), option);
      if (n < 1 || n > 160 || n != std::floor(n)) throw UsageError(option + ": must be a whole number in [1, 160]");
      options.points = static_cast<int>(n);
    } else if (option == "--trace") {
      options.trace_path = value();
    } else if (option == "--speed") {
      options.speed_rad_s = parse_double(value(), option);
    } else if (option == "--placement") {
      options.placement_method = value();
      if (*options.placement_method != "automatic" && *options.placement_method != "schur" &&
          *options.placement_method != "robust") {
        throw UsageError("--placement '" + *options.placement_method + "': must be automatic, schur or robust");
      }
    } else if (option == "--observer-placement") {
      options.observer_placement_method = one_of(value(), option, {"automatic", "schur", "robust"});
    } else if (option == "--poles") {
      options.poles = parse_pole_list(value(), option);
    } else if (option == "--observer-poles") {
      options.observer_poles = parse_pole_list(value(), option);
    } else if (option == "--frequencies") {
      options.frequencies_hz = parse_number_list(value(), option);
    } else if (option == "--no-axial") {
      options.axial = false;
    } else {
      throw UsageError("unknown option '" + option + "'");
    }
  }
  if (options.step == "twin-frf" && options.frequencies_hz.empty()) {
    throw UsageError("--step twin-frf: needs --frequencies");
  }
  for (double f : options.frequencies_hz)
    if (!(f > 0.0)) throw UsageError("--frequencies: every frequency must be > 0");
  if (!options.poles.empty() && options.method != "pole_placement") {
    throw UsageError("--poles: only valid with --method pole_placement");
  }
  return options;
}

}  // namespace commission
