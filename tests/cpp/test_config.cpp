// The strict config loader: the default file loads with the paper's values, and every kind of
// mistake fails with a message that names the key and the file.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "config/config_loader.hpp"

using namespace roadprofile;

namespace {
std::string default_text() {
  std::ifstream in("config/paper_halfcar.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
std::string replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}
std::string error_of(const std::string& text) {
  try {
    parse_config(text, "test.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, DefaultFileHasThePapersTable1AndSensors) {
  const SystemConfig c = load_config("config/paper_halfcar.yaml");
  EXPECT_DOUBLE_EQ(c.vehicle.body_mass_kg, 765.0);
  EXPECT_DOUBLE_EQ(c.vehicle.front_suspension_stiffness_npm, 22000.0);
  EXPECT_DOUBLE_EQ(c.vehicle.tyre_stiffness_npm, 182000.0);
  EXPECT_DOUBLE_EQ(c.vehicle.wheelbase_m, 2.703);
  EXPECT_DOUBLE_EQ(c.vehicle.pitch_inertia_kgm2, 900.0);
  ASSERT_EQ(c.lasers.size(), 2u);
  EXPECT_EQ(c.lasers[0].sensor_id, "LASER_1");
  EXPECT_DOUBLE_EQ(c.lasers[0].ahead_of_front_axle_m, 1.0);
  EXPECT_DOUBLE_EQ(c.lasers[1].ahead_of_front_axle_m, 0.61);
  // 70.4 degrees to the road = 19.6 degrees from vertical.
  EXPECT_NEAR(90.0 - c.lasers[1].beam_angle_from_vertical_deg, 70.4, 1e-12);
  EXPECT_DOUBLE_EQ(c.sensors.rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(c.sensors.speed_rate_hz, 5.0);
  EXPECT_GE(c.estimator.reorder_window_s, 0.25);
}

TEST(Config, MissingKeyIsNamedWithTheFile) {
  const std::string e = error_of(replace(default_text(), "  wheelbase_m: 2.703", ""));
  EXPECT_NE(e.find("test.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("'vehicle.wheelbase_m' is missing"), std::string::npos) << e;
}

TEST(Config, MisspelledKeyIsNamedWithASuggestion) {
  const std::string e = error_of(replace(default_text(), "body_mass_kg", "body_mas_kg"));
  EXPECT_NE(e.find("'vehicle.body_mas_kg' is not a known key"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'vehicle.body_mass_kg'"), std::string::npos) << e;
}

TEST(Config, MisspelledKeyInsideTheLaserListIsNamedWithItsIndex) {
  const std::string text = default_text();
  const size_t second = text.find("mount_height_m", text.find("LASER_2"));
  std::string t = text;
  t.replace(second, std::string("mount_height_m").size(), "mount_hieght_m");
  const std::string e = error_of(t);
  EXPECT_NE(e.find("'lasers[1].mount_hieght_m' is not a known key"), std::string::npos) << e;
}

TEST(Config, WrongTypeIsNamed) {
  const std::string e = error_of(replace(default_text(), "cg_height_m: 0.55", "cg_height_m: tall"));
  EXPECT_NE(e.find("'vehicle.cg_height_m' has the wrong type"), std::string::npos) << e;
}

TEST(Config, UnknownModeIsNamed) {
  const std::string e = error_of(replace(default_text(), "mode: complementary", "mode: magic"));
  EXPECT_NE(e.find("'estimator.mode' must be"), std::string::npos) << e;
}

TEST(Config, PhysicallyImpossibleValueIsNamed) {
  const std::string e = error_of(replace(default_text(), "body_mass_kg: 765.0", "body_mass_kg: -1"));
  EXPECT_NE(e.find("vehicle.body_mass_kg must be a positive number"), std::string::npos) << e;
}

TEST(Config, ReorderWindowBelowGpsLatencyIsRefused) {
  const std::string e = error_of(replace(default_text(), "reorder_window_s: 0.3", "reorder_window_s: 0.1"));
  EXPECT_NE(e.find("estimator.reorder_window_s"), std::string::npos) << e;
}

TEST(Config, MissingFileSaysSo) {
  try {
    load_config("no/such/file.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/file.yaml: cannot open"), std::string::npos);
  }
}

TEST(Config, YamlRoundTripGivesTheSameConfig) {
  const SystemConfig a = load_config("config/paper_halfcar.yaml");
  const SystemConfig b = parse_config(to_yaml(a, "calibrated"), "roundtrip");
  EXPECT_EQ(to_yaml(a), to_yaml(b));
}
