#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "config/loader/ethercat_config.hpp"
#include "tests/support/ethercat_machine_config.hpp"

using nlohmann::json;

namespace {
json ethercat_document() {
  std::ifstream in(ECAT_CONFIG_FILE);
  return json::parse(in);
}
std::string ethercat_error_key(const json& doc) {
  try {
    cfg::parse_ethercat_config(doc);
  } catch (const cfg::EthercatConfigError& e) {
    return e.key() + " | " + e.what();
  }
  return "no error";
}
}  // namespace

TEST(EthercatConfigLoader, ShippedFileMatchesTheMachineSegment) {
  const auto c = cfg::load_ethercat_config(ECAT_CONFIG_FILE);
  const auto want = ecat_test::machine_config();
  ASSERT_EQ(c.slaves.size(), want.slaves.size());
  for (std::size_t i = 0; i < c.slaves.size(); ++i) {
    EXPECT_EQ(c.slaves[i].name, want.slaves[i].name);
    EXPECT_EQ(c.slaves[i].role, want.slaves[i].role);
    EXPECT_EQ(c.slaves[i].vendor_id, want.slaves[i].vendor_id);
    EXPECT_EQ(c.slaves[i].product_code, want.slaves[i].product_code);
    EXPECT_EQ(c.slaves[i].revision, want.slaves[i].revision);
    EXPECT_EQ(c.slaves[i].serial, want.slaves[i].serial);
    EXPECT_EQ(c.slaves[i].input_bytes, want.slaves[i].input_bytes);
    EXPECT_EQ(c.slaves[i].output_bytes, want.slaves[i].output_bytes);
  }
  EXPECT_EQ(c.cycle_us, 50u);
  EXPECT_EQ(c.logical_base, 0x00010000u);
  EXPECT_EQ(c.consecutive_failures_to_trip, 100u);
}

TEST(EthercatConfigLoader, BadInputNamesKeyAndValue) {
  json d = ethercat_document();
  d["slaves"][2]["vendor_id"] = "0xZZ";
  EXPECT_EQ(ethercat_error_key(d), "slaves[2].vendor_id | slaves[2].vendor_id = \"0xZZ\": not an unsigned integer");
  d = ethercat_document();
  d["slaves"][1]["role"] = "radial";
  EXPECT_NE(ethercat_error_key(d).find("slaves[1].role | slaves[1].role = \"radial\": must be sensor"), std::string::npos);
  d = ethercat_document();
  d["cycle_usec"] = 50;
  EXPECT_EQ(ethercat_error_key(d), "cycle_usec | unknown key 'cycle_usec' in ethercat config");
  d = ethercat_document();
  d["slaves"][0]["input_bytes"] = 70000;
  EXPECT_EQ(ethercat_error_key(d), "slaves[0].input_bytes | slaves[0].input_bytes = 70000: larger than 65535");
  d = ethercat_document();
  d["slaves"][3]["output_bytes"] = 12;
  EXPECT_EQ(ethercat_error_key(d), "slaves[3] (levitation_nd_drive).output_bytes | ethercat config: slaves[3] (levitation_nd_drive)"
                          ".output_bytes: 12 does not match the process image (10)");
  d = ethercat_document();
  d["slaves"][4].erase("revision");
  EXPECT_EQ(ethercat_error_key(d), "slaves[4].revision | slaves[4].revision is missing");
  d = ethercat_document();
  d["consecutive_failures_to_trip"] = -1;
  EXPECT_NE(ethercat_error_key(d).find("consecutive_failures_to_trip = -1"), std::string::npos);
}
