// config/rig-sim.json and its loader: every field read and validated, errors name the key.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>

#include "config/loader/rig_sim_config.hpp"
#include "rt/twin/digital_twin.hpp"

namespace {

nlohmann::json shipped() {
  std::ifstream in("config/rig-sim.json");  // tests run in the repository root
  EXPECT_TRUE(in.good());
  return nlohmann::json::parse(in);
}

std::string error_of(const nlohmann::json& doc, std::string* key = nullptr) {
  try {
    (void)cfg::rig_sim_parameters_from_json(doc);
  } catch (const cfg::RigSimConfigError& e) {
    if (key) *key = e.key();
    return e.what();
  }
  return "";
}

double relative_difference(double truth, double nominal) { return std::abs(truth - nominal) / nominal; }

}  // namespace

TEST(RigSimConfig, ShippedFileLoadsAndDiffersFromTable1ByAFewPercent) {
  const auto p = cfg::load_rig_sim_config("config/rig-sim.json");
  EXPECT_DOUBLE_EQ(p.rotor.mass_kg, 11.9);
  // "Deliberately not identical to machine.json": a few percent off Table 1, not wildly.
  for (const auto& [truth, nominal] : {std::pair{p.rotor.mass_kg, 11.65},
                                       std::pair{p.bearing_d.position_stiffness_n_per_m, 672e3},
                                       std::pair{p.bearing_nd.position_stiffness_n_per_m, 672e3},
                                       std::pair{p.bearing_d.current_stiffness_n_per_a, 29.0},
                                       std::pair{p.bearing_nd.current_stiffness_n_per_a, 29.0},
                                       std::pair{p.levitation_drive.winding_resistance_ohm, 0.27},
                                       std::pair{p.levitation_drive.winding_inductance_h, 3.27e-3}}) {
    EXPECT_GT(relative_difference(truth, nominal), 0.005);
    EXPECT_LT(relative_difference(truth, nominal), 0.08);
  }
  EXPECT_GE(p.bending.frequency_hz, 1.0);
  EXPECT_LE(p.bending.frequency_hz, 750.0);
  EXPECT_GE(p.bending.damping_ratio, 0.005);
  EXPECT_LE(p.bending.damping_ratio, 0.01);
  EXPECT_LT(p.bending.shape_bearing_d * p.bending.shape_sensor_d, 0.0);  // non-collocated
  EXPECT_DOUBLE_EQ(p.backup.radial_clearance_m, 0.3e-3);
  EXPECT_TRUE(p.simulation.start_on_backup_bearings);
  EXPECT_EQ(p.simulation.seed, 20261211u);
  // The twin accepts it and starts resting on the backup bearings.
  rt::twin::DigitalTwin twin(p);
  EXPECT_NEAR(twin.true_state().q.y(), -p.backup.radial_clearance_m, 15e-6);
}

TEST(RigSimConfig, EveryParameterHasASource) {
  const auto doc = shipped();
  int count = 0;
  for (const auto& [group, fields] : doc.items()) {
    if (group[0] == '_') continue;
    for (const auto& [key, entry] : fields.items()) {
      ASSERT_TRUE(entry.contains("source")) << group << "." << key;
      EXPECT_FALSE(entry.at("source").get<std::string>().empty()) << group << "." << key;
      ++count;
    }
  }
  EXPECT_EQ(count, 99);
}

TEST(RigSimConfig, OutOfRangeValueIsRejectedNamingKeyAndValue) {
  auto doc = shipped();
  doc["rotor"]["mass_kg"]["value"] = -1.0;
  std::string key;
  const std::string message = error_of(doc, &key);
  EXPECT_EQ(key, "rotor.mass_kg.value");
  EXPECT_NE(message.find("rotor.mass_kg"), std::string::npos) << message;
  EXPECT_NE(message.find("-1"), std::string::npos) << message;
}

TEST(RigSimConfig, MissingTypoWrongTypeAndMissingSourceAreRejected) {
  {
    auto doc = shipped();
    doc["levitation_drive"].erase("winding_resistance_ohm");
    std::string key;
    EXPECT_NE(error_of(doc, &key).find("missing"), std::string::npos);
    EXPECT_EQ(key, "levitation_drive.winding_resistance_ohm");
  }
  {
    auto doc = shipped();
    doc["bending"]["frequncy_hz"] = {{"value", 600.0}, {"source", "typo"}};
    std::string key;
    EXPECT_NE(error_of(doc, &key).find("unknown key"), std::string::npos);
    EXPECT_EQ(key, "bending.frequncy_hz");
  }
  {
    auto doc = shipped();
    doc["motor"]["pole_pairs"]["value"] = 2.5;
    std::string key;
    EXPECT_NE(error_of(doc, &key).find("integer"), std::string::npos);
    EXPECT_EQ(key, "motor.pole_pairs.value");
  }
  {
    auto doc = shipped();
    doc["sensors"]["lsb_m"].erase("source");
    std::string key;
    EXPECT_NE(error_of(doc, &key).find("source"), std::string::npos);
    EXPECT_EQ(key, "sensors.lsb_m.source");
  }
  {
    auto doc = shipped();
    doc["simulation"]["start_on_backup_bearings"]["value"] = "yes";
    std::string key;
    EXPECT_FALSE(error_of(doc, &key).empty());
    EXPECT_EQ(key, "simulation.start_on_backup_bearings.value");
  }
  {
    auto doc = shipped();
    doc.erase("axial");
    std::string key;
    EXPECT_NE(error_of(doc, &key).find("missing group"), std::string::npos);
    EXPECT_EQ(key, "axial");
  }
}

TEST(RigSimConfig, CrossFieldConsistencyIsChecked) {
  {
    auto doc = shipped();
    doc["torque_drive"]["current_sample_time_s"]["value"] = 3e-5;  // does not divide 50 µs
    std::string key;
    EXPECT_NE(error_of(doc, &key).find("divide"), std::string::npos);
    EXPECT_EQ(key, "torque_drive.current_sample_time_s");
  }
  {
    auto doc = shipped();
    doc["axial"]["initial_position_m"]["value"] = 1e-3;  // beyond the 0.3 mm stop
    std::string key;
    EXPECT_FALSE(error_of(doc, &key).empty());
    EXPECT_EQ(key, "axial.initial_position_m.value");
  }
  {
    auto doc = shipped();
    doc["levitation_drive"]["pm_flux_linkage_wb"]["value"] = 0.02;  // suspension winding sees no PM EMF
    std::string key;
    EXPECT_FALSE(error_of(doc, &key).empty());
    EXPECT_EQ(key, "levitation_drive.pm_flux_linkage_wb.value");
  }
}

TEST(RigSimConfig, UnreadableFileIsAClearError) {
  EXPECT_THROW(cfg::load_rig_sim_config("config/does-not-exist.json"), cfg::RigSimConfigError);
}
