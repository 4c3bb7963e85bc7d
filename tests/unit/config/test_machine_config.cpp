#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "config/loader/machine_config.hpp"

namespace {

nlohmann::json shipped_document() {
  std::ifstream stream(std::string(BC_CONFIG_DIR) + "/machine.json");
  return nlohmann::json::parse(stream);
}

std::string error_key(const nlohmann::json& document) {
  try {
    (void)cfg::parse_machine_parameters(document);
  } catch (const cfg::ConfigError& error) {
    return error.key() + " | " + error.what();
  }
  return "<no error>";
}

TEST(MachineConfig, ShippedFileLoadsWithTable1Values) {
  const auto p = cfg::load_machine_parameters(BC_CONFIG_DIR);
  EXPECT_DOUBLE_EQ(p.mass_kg, 11.65);
  EXPECT_DOUBLE_EQ(p.transverse_inertia_kgm2, 0.232);
  EXPECT_DOUBLE_EQ(p.a_m, 0.1075);
  EXPECT_DOUBLE_EQ(p.d_m, 0.211);
  EXPECT_DOUBLE_EQ(p.position_stiffness_n_per_m, 672e3);
  EXPECT_DOUBLE_EQ(p.current_stiffness_n_per_a, 29.0);
  EXPECT_DOUBLE_EQ(p.winding_inductance_h, 3.27e-3);
  EXPECT_DOUBLE_EQ(p.sample_time_s, 50e-6);
  EXPECT_DOUBLE_EQ(p.bryson.max_output_deviation_m, 25e-6);
  EXPECT_DOUBLE_EQ(p.bryson.max_input_a, 2.0);
  // The PI assumption is the pole-cancelling one: K_p = ω_bw L, K_i = ω_bw R (to the file's rounding).
  EXPECT_NEAR(p.current_loop_kp_v_per_a, p.current_loop_bandwidth_rad_s * p.winding_inductance_h, 1e-3);
  EXPECT_NEAR(p.current_loop_ki_v_per_a_s, p.current_loop_bandwidth_rad_s * p.winding_resistance_ohm, 1e-2);
  // Every value documents its source.
  const auto document = shipped_document();
  for (const auto& [key, value] : document.items()) {
    if (key == "description") continue;
    if (key == "axial" || key == "bryson") {
      for (const auto& [inner, entry] : value.items()) {
        if (inner != "description") {
          EXPECT_TRUE(entry.contains("source") && entry.contains("note")) << key << "." << inner;
        }
      }
      continue;
    }
    EXPECT_TRUE(value.contains("source") && value.contains("note")) << key;
  }
}

TEST(MachineConfig, SerialiserRoundTrips) {
  auto p = cfg::load_machine_parameters(BC_CONFIG_DIR);
  p.mass_kg = 12.5;
  p.axial.current_stiffness_n_per_a = 33.0;
  const auto again = cfg::parse_machine_parameters(cfg::machine_parameters_to_json(p));
  EXPECT_DOUBLE_EQ(again.mass_kg, 12.5);
  EXPECT_DOUBLE_EQ(again.axial.current_stiffness_n_per_a, 33.0);
  EXPECT_DOUBLE_EQ(again.bryson.integral_weight, p.bryson.integral_weight);
}

TEST(MachineConfig, BareNumbersAreAccepted) {
  auto document = cfg::machine_parameters_to_json(cfg::load_machine_parameters(BC_CONFIG_DIR));
  document["mass_kg"] = 11.0;
  EXPECT_DOUBLE_EQ(cfg::parse_machine_parameters(document).mass_kg, 11.0);
}

TEST(MachineConfig, ErrorsNameTheKeyAndValue) {
  const auto base = shipped_document();
  auto d = base;
  d["mass_kg"]["value"] = -3.0;
  EXPECT_NE(error_key(d).find("mass_kg = -3"), std::string::npos) << error_key(d);
  d = base;
  d["axial"]["current_stiffness_n_per_a"]["value"] = "forty";
  EXPECT_EQ(error_key(d).rfind("axial.current_stiffness_n_per_a |", 0), 0u) << error_key(d);
  EXPECT_NE(error_key(d).find("\"forty\""), std::string::npos);
  d = base;
  d.erase("c_m");
  EXPECT_EQ(error_key(d).rfind("c_m |", 0), 0u) << error_key(d);
  d = base;
  d["position_stiffness_n_per_m"]["unit"] = "N/mm";
  EXPECT_EQ(error_key(d).rfind("position_stiffness_n_per_m |", 0), 0u) << error_key(d);
  d = base;
  d["mass_kgg"] = 1.0;
  EXPECT_EQ(error_key(d).rfind("mass_kgg |", 0), 0u) << error_key(d);
  d = base;
  d["bryson"] = 3;
  EXPECT_EQ(error_key(d).rfind("bryson |", 0), 0u) << error_key(d);
  d = base;
  d["backup_clearance_m"]["value"] = 1e-3;  // larger than the air gap
  EXPECT_EQ(error_key(d).rfind("backup_clearance_m |", 0), 0u) << error_key(d);
  EXPECT_EQ(error_key(nlohmann::json::array()).rfind(" |", 0), 0u);
}

TEST(MachineConfig, FileErrors) {
  EXPECT_THROW((void)cfg::load_machine_parameters("/nonexistent/dir"), cfg::ConfigError);
  const auto path = std::filesystem::temp_directory_path() / "core_bad_machine.json";
  {
    std::ofstream out(path);
    out << "{ not json";
  }
  try {
    (void)cfg::load_machine_parameters(path);
    FAIL();
  } catch (const cfg::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("not valid JSON"), std::string::npos);
  }
  std::filesystem::remove(path);
}

}  // namespace

