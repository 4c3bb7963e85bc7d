// config/server.json loader: defaults, ranges and unknown keys, each error naming its key.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "config/loader/server_config.hpp"

namespace {

std::string server_config_error_key(const nlohmann::json& doc) {
  try {
    cfg::parse_server_config(doc);
  } catch (const cfg::ServerConfigError& e) {
    return e.key();
  }
  return "<accepted>";
}

}  // namespace

TEST(ServerConfig, TheShippedFileLoadsWithItsDocumentedValues) {
  const cfg::ServerConfig c = cfg::load_server_config(BC_CONFIG_DIR "/server.json");
  EXPECT_EQ(c.bind_address, "127.0.0.1");
  EXPECT_EQ(c.port, 8080);
  EXPECT_EQ(c.rig, "sim");
  EXPECT_DOUBLE_EQ(c.max_speed_rpm, 3000.0);
}

TEST(ServerConfig, MaxSpeedIsReadAndBoundedByTheNominalSpeed) {
  EXPECT_DOUBLE_EQ(cfg::parse_server_config({{"max_speed_rpm", 600}}).max_speed_rpm, 600.0);
  EXPECT_DOUBLE_EQ(cfg::parse_server_config(nlohmann::json::object()).max_speed_rpm, 3000.0);
  EXPECT_EQ(server_config_error_key({{"max_speed_rpm", 30001}}), "max_speed_rpm");  // above Table 1's 30 000 r/min
  EXPECT_EQ(server_config_error_key({{"max_speed_rpm", 0}}), "max_speed_rpm");
  EXPECT_EQ(server_config_error_key({{"max_speed_rpm", "fast"}}), "max_speed_rpm");
}

TEST(ServerConfig, BadValuesAndUnknownKeysNameTheirKey) {
  EXPECT_EQ(server_config_error_key({{"port", 70000}}), "port");
  EXPECT_EQ(server_config_error_key({{"rig", "can:0"}}), "rig");
  EXPECT_EQ(server_config_error_key({{"rig_clock", "sundial"}}), "rig_clock");
  EXPECT_EQ(server_config_error_key({{"max_sped_rpm", 100}}), "max_sped_rpm");
  EXPECT_EQ(server_config_error_key({{"allowed_origins", "http://x"}}), "allowed_origins");
  EXPECT_EQ(server_config_error_key({{"rig", "ethercat:eth0"}}), "<accepted>");
}

TEST(ServerConfig, AnErrorMessageQuotesAHostileValueSafely) {
  // Invalid UTF-8 and a long value: the message is still built, and cut short.
  const std::string bad_utf8 = "\xff\xfe";
  try {
    cfg::parse_server_config({{"bind", 5}});
    FAIL() << "bind = 5 accepted";
  } catch (const cfg::ServerConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bind = 5"), std::string::npos) << e.what();
  }
  try {
    cfg::parse_server_config({{"port", std::string(500, 'x') + bad_utf8}});
    FAIL() << "a string port accepted";
  } catch (const cfg::ServerConfigError& e) {
    EXPECT_EQ(e.key(), "port");
    EXPECT_LT(std::string(e.what()).size(), 200u) << e.what();
  }
}

TEST(ServerConfig, StorageBudgetAndFloorAreWholeByteCountsNamedByTheirKey) {
  const auto c = cfg::parse_server_config({{"storage", {{"budget_bytes", 3000000}, {"free_floor_bytes", 0}}}});
  EXPECT_EQ(c.storage.budget_bytes, 3000000);
  EXPECT_EQ(c.storage.free_floor_bytes, 0);
  const auto unset = cfg::parse_server_config(nlohmann::json::object());
  EXPECT_FALSE(unset.storage.budget_bytes.has_value()) << "no key: derived from the disk at start";
  EXPECT_FALSE(unset.storage.free_floor_bytes.has_value());
  EXPECT_EQ(cfg::parse_server_config({{"storage", {{"budget_bytes", 5}}}}).storage.free_floor_bytes, std::nullopt);
  EXPECT_EQ(server_config_error_key({{"storage", {{"budget_bytes", -1}}}}), "storage.budget_bytes");
  EXPECT_EQ(server_config_error_key({{"storage", {{"budget_bytes", 1.5}}}}), "storage.budget_bytes");
  EXPECT_EQ(server_config_error_key({{"storage", {{"budget_bytes", "1G"}}}}), "storage.budget_bytes");
  EXPECT_EQ(server_config_error_key({{"storage", {{"free_floor_bytes", -4096}}}}), "storage.free_floor_bytes");
  EXPECT_EQ(server_config_error_key({{"storage", {{"budget", 5}}}}), "storage.budget");
  EXPECT_EQ(server_config_error_key({{"storage", 5}}), "storage");
  EXPECT_EQ(server_config_error_key({{"storage", {{"budget_bytes", 18446744073709551615ull}}}}), "storage.budget_bytes");
}
