// The observer-method option of a design request as parsed from JSON (config/loader/design_json):
// Kalman by default, the paper's factor observer when asked for (or implied by its inputs), and a
// named error when inputs of the two methods are mixed.
#include <gtest/gtest.h>

#include "config/loader/design_json.hpp"

namespace {

using rt::design::ObserverMethod;

std::string key_of(const nlohmann::json& body) {
  try {
    (void)cfg::parse_radial_design_request(body, rt::model::MachineParameters{});
  } catch (const cfg::ConfigError& error) {
    return error.key();
  }
  return "<no error>";
}

TEST(ObserverRequestJson, KalmanByDefaultPlacementWhenAskedOrImplied) {
  const rt::model::MachineParameters p;
  const auto plain = cfg::parse_radial_design_request(nlohmann::json::object(), p);
  EXPECT_EQ(plain.observer_method, ObserverMethod::kalman);
  const auto noise = cfg::parse_radial_design_request(
      {{"observer_method", "kalman"}, {"observer_process_noise_a", 0.05}, {"observer_sensor_noise_m", 0.5e-6}}, p);
  EXPECT_EQ(noise.observer_method, ObserverMethod::kalman);
  EXPECT_DOUBLE_EQ(noise.observer_process_noise_a, 0.05);
  EXPECT_DOUBLE_EQ(noise.observer_sensor_noise_m, 0.5e-6);
  const auto factor = cfg::parse_radial_design_request({{"observer_factor", 4.0}}, p);
  EXPECT_EQ(factor.observer_method, ObserverMethod::pole_placement);  // implied: requests from before
  EXPECT_DOUBLE_EQ(factor.observer_factor, 4.0);
  const auto named = cfg::parse_radial_design_request({{"observer_method", "pole_placement"}}, p);
  EXPECT_EQ(named.observer_method, ObserverMethod::pole_placement);
  // The JSON of a design says which observer it has.
  const auto design = rt::design::design_radial(p, plain);
  const nlohmann::json out = cfg::radial_design_to_json(design);
  EXPECT_EQ(out["observer"]["method"], "kalman");
  EXPECT_LT(out["observer"]["dare_relative_residual"].get<double>(), 1e-10);
  EXPECT_EQ(out["inputs"]["observer_method"], "kalman");
}

TEST(ObserverRequestJson, BadOrMixedObserverInputsNameTheKey) {
  EXPECT_EQ(key_of({{"observer_method", "luenberger"}}), "observer_method");
  EXPECT_EQ(key_of({{"observer_method", 3}}), "observer_method");
  EXPECT_EQ(key_of({{"observer_method", "kalman"}, {"observer_factor", 4.0}}), "observer_factor");
  EXPECT_EQ(key_of({{"observer_method", "pole_placement"}, {"observer_sensor_noise_m", 1e-6}}),
            "observer_sensor_noise_m");
  EXPECT_EQ(key_of({{"observer_factor", 4.0}, {"observer_process_noise_a", 0.1}}), "observer_process_noise_a");
  EXPECT_EQ(key_of({{"observer_process_noise_a", "0.1"}}), "observer_process_noise_a");
}

}  // namespace
