// Design request parsing and the design/model JSON of config/loader/design_json.
#include <gtest/gtest.h>

#include "config/loader/design_json.hpp"

namespace {

TEST(DesignJson, RequestDefaultsComeFromTheMachine) {
  const auto p = cfg::load_machine_parameters(BC_CONFIG_DIR);
  const auto request = cfg::parse_radial_design_request(nlohmann::json::object(), p);
  EXPECT_EQ(request.method, rt::design::DesignMethod::lqr);
  EXPECT_DOUBLE_EQ(request.max_output_deviation_m, p.bryson.max_output_deviation_m);
  EXPECT_DOUBLE_EQ(request.integral_weight, p.bryson.integral_weight);
  const auto placed = cfg::parse_radial_design_request(
      {{"method", "pole_placement"}, {"poles", {0.9, {{"re", 0.8}, {"im", 0.1}}, {{"re", 0.8}, {"im", -0.1}}}},
       {"placement_method", "schur"}},
      p);
  ASSERT_EQ(placed.requested_poles.size(), 3u);
  EXPECT_DOUBLE_EQ(placed.requested_poles[1].imag(), 0.1);
  EXPECT_EQ(placed.placement_method, rt::design::PlacementMethod::schur);
}

TEST(DesignJson, BadRequestsNameTheKey) {
  const auto p = cfg::load_machine_parameters(BC_CONFIG_DIR);
  auto key_of = [&](const nlohmann::json& body) {
    try {
      (void)cfg::parse_radial_design_request(body, p);
    } catch (const cfg::ConfigError& error) {
      return error.key();
    }
    return std::string("<no error>");
  };
  EXPECT_EQ(key_of({{"method", "pid"}}), "method");
  EXPECT_EQ(key_of({{"max_input_a", "2"}}), "max_input_a");
  EXPECT_EQ(key_of({{"method", "pole_placement"}, {"poles", {0.9, "x"}}}), "poles[1]");
  EXPECT_EQ(key_of({{"poles", {0.9}}}), "poles");  // poles with LQR
  EXPECT_EQ(key_of({{"placement_method", "fast"}}), "placement_method");
  EXPECT_EQ(key_of({{"m_n", 1e-6}}), "m_n");
}

TEST(DesignJson, ModelAndDesignCarryTheMatrices) {
  const auto p = cfg::load_machine_parameters(BC_CONFIG_DIR);
  const auto model = cfg::model_to_json(p);
  EXPECT_EQ(model["A"].size(), 12u);
  EXPECT_EQ(model["Phi_a"].size(), 16u);
  EXPECT_NEAR(model["reference_numbers"]["translation_pole_rad_s"].get<double>(), 339.7, 0.05);
  const auto design = rt::design::design_radial(p, rt::design::default_request(p, rt::design::DesignMethod::lqr));
  const auto json = cfg::radial_design_to_json(design);
  for (const char* key : {"A", "B", "C", "Phi", "Gamma", "Phi_a", "Gamma_a", "Q", "R", "K", "K_I", "L", "P",
                          "closed_loop_poles", "observer_poles", "dare", "inputs"}) {
    EXPECT_TRUE(json.contains(key)) << key;
  }
  EXPECT_EQ(json["K"].size(), 4u);
  EXPECT_EQ(json["K"][0].size(), 12u);
  EXPECT_DOUBLE_EQ(json["K"][1][5].get<double>(), design.k(1, 5));
  EXPECT_EQ(json["closed_loop_poles"].size(), 16u);
}

}  // namespace
