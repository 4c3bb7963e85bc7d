#include "tools/commission/command_line.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace commission {
namespace {

double parse_double(const std::string& text, const std::string& option) {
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
  return "usage: commission [--config DIR] [--step model|design] [--method lqr|pole_placement]\n"
         "                  [--m-n METRES] [--u-max AMPS] [--integral-weight W] [--integrator-gain G]\n"
         "                  [--poles LIST] [--observer-poles LIST] [--observer-factor F]\n"
         "                  [--placement automatic|schur|robust] [--speed RAD_PER_S]\n"
         "                  [--frequencies HZ,HZ,...] [--no-axial]\n"
         "Prints the model (step I) or a radial + axial design (steps II-III) as JSON.\n"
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
      options.step = value();
      if (options.step != "model" && options.step != "design") {
        throw UsageError("--step '" + options.step + "': must be model or design");
      }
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
    } else if (option == "--speed") {
      options.speed_rad_s = parse_double(value(), option);
    } else if (option == "--placement") {
      options.placement_method = value();
      if (*options.placement_method != "automatic" && *options.placement_method != "schur" &&
          *options.placement_method != "robust") {
        throw UsageError("--placement '" + *options.placement_method + "': must be automatic, schur or robust");
      }
    } else if (option == "--poles") {
      options.poles = parse_pole_list(value(), option);
    } else if (option == "--observer-poles") {
      options.observer_poles = parse_pole_list(value(), option);
    } else if (option == "--frequencies") {
      std::stringstream stream(value());
      std::string item;
      while (std::getline(stream, item, ',')) options.frequencies_hz.push_back(parse_double(item, option));
    } else if (option == "--no-axial") {
      options.axial = false;
    } else {
      throw UsageError("unknown option '" + option + "'");
    }
  }
  if (!options.poles.empty() && options.method != "pole_placement") {
    throw UsageError("--poles: only valid with --method pole_placement");
  }
  return options;
}

}  // namespace commission
