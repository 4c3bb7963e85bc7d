#include "tools/commission/twin_frf.hpp"

#include <cmath>
#include <complex>
#include <numbers>

#include "config/loader/rig_sim_config.hpp"
#include "rt/twin/digital_twin.hpp"

namespace commission {

nlohmann::json twin_frf_json(const std::string& rig_sim_file, const std::vector<double>& frequencies_hz, int latency_cycles) {
  const rt::twin::RigSimParameters truth = cfg::load_rig_sim_config(rig_sim_file);
  const rt::twin::DigitalTwin twin(truth);
  const std::vector<Eigen::Matrix4cd> h = twin.linearised_plant_frf(frequencies_hz);
  const double ts = truth.simulation.cycle_time_s;
  nlohmann::json g = nlohmann::json::array(), mag = nlohmann::json::array(), phase = nlohmann::json::array();
  for (std::size_t k = 0; k < frequencies_hz.size(); ++k) {
    const std::complex<double> staging = std::polar(1.0, -2.0 * std::numbers::pi * frequencies_hz[k] * ts * latency_cycles);
    nlohmann::json gk = nlohmann::json::array(), mk = nlohmann::json::array(), pk = nlohmann::json::array();
    for (int i = 0; i < 4; ++i) {
      nlohmann::json gi = nlohmann::json::array(), mi = nlohmann::json::array(), pi = nlohmann::json::array();
      for (int j = 0; j < 4; ++j) {
        const std::complex<double> v = h[k](i, j) * staging;
        gi.push_back({v.real(), v.imag()});
        mi.push_back(20.0 * std::log10(std::abs(v)));
        pi.push_back(std::arg(v) * 180.0 / std::numbers::pi);
      }
      gk.push_back(gi);
      mk.push_back(mi);
      pk.push_back(pi);
    }
    g.push_back(gk);
    mag.push_back(mk);
    phase.push_back(pk);
  }
  return {{"step", "twin-frf"},
          {"rig_sim", rig_sim_file},
          {"latency_cycles", latency_cycles},
          {"outputs", {"x_D", "y_D", "x_ND", "y_ND"}},
          {"inputs", {"x_D", "y_D", "x_ND", "y_ND"}},
          {"frequency_hz", frequencies_hz},
          {"G", g},
          {"G_magnitude_db", mag},
          {"G_phase_deg", phase},
          {"note", "the twin's linearisation at standstill (current loops, delay, rigid rotor, bending mode) times "
                   "the loop's output staging e^{-j w T L}: the plant an identification on this twin measures, m/A"}};
}

}  // namespace commission
