#include "dynamics/machine.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "dynamics/model.h"
#include "tests/support/run_trowel.h"

namespace trowel::dynamics {
namespace {

using nlohmann::json;

// The reference profile as JSON, edited by `edit`, then parsed.
std::string ParseError(const std::function<void(json&)>& edit) {
  json doc = json::parse(MachineToJson(Machine{}));
  edit(doc);
  std::string error;
  const auto machine = ParseMachineJson(doc.dump(), &error);
  EXPECT_FALSE(machine.has_value()) << doc.dump();
  return error;
}

TEST(Machine, ReferenceProfileIsValidAndRoundTrips) {
  const Machine m;
  std::string error;
  EXPECT_TRUE(ValidateMachine(m, &error)) << error;
  const auto parsed = ParseMachineJson(MachineToJson(m), &error);
  ASSERT_TRUE(parsed) << error;
  EXPECT_EQ(parsed->name, "paper-reference");
  EXPECT_EQ(parsed->mass_kg, 350.0);
  EXPECT_FALSE(parsed->yaw_inertia_kg_m2.has_value());
  EXPECT_NEAR(parsed->YawInertia(), 350.0 * (0.45 * 0.45 + 0.5 * 0.45 * 0.45), 1e-12);
  EXPECT_EQ(parsed->disc_speed_radps[0], kPi);
  EXPECT_EQ(parsed->mortar.stiffness_n_per_m3, 1.4e5);
  EXPECT_EQ(MachineToJson(*parsed), MachineToJson(m));
}

TEST(Machine, GivenYawInertiaIsUsed) {
  json doc = json::parse(MachineToJson(Machine{}));
  doc["yaw_inertia_kg_m2"] = 80.0;
  std::string error;
  const auto m = ParseMachineJson(doc.dump(), &error);
  ASSERT_TRUE(m) << error;
  EXPECT_EQ(m->YawInertia(), 80.0);
}

TEST(Machine, NameMayBeLeftOut) {
  std::string error;
  json doc = json::parse(MachineToJson(Machine{}));
  doc.erase("name");
  EXPECT_TRUE(ParseMachineJson(doc.dump(), &error)) << error;
}

TEST(MachineErrors, NotJsonOrNotAnObject) {
  std::string error;
  EXPECT_FALSE(ParseMachineJson("{\"mass_kg\": ", &error));
  EXPECT_NE(error.find("machine profile is not valid JSON"), std::string::npos) << error;
  EXPECT_FALSE(ParseMachineJson("[1, 2]", &error));
  EXPECT_EQ(error, "machine profile must be a JSON object");
}

TEST(MachineErrors, MissingKey) {
  EXPECT_EQ(ParseError([](json& d) { d.erase("mass_kg"); }),
            "machine profile key \"mass_kg\": missing");
  EXPECT_EQ(ParseError([](json& d) { d["mortar"].erase("friction"); }),
            "machine profile key \"mortar.friction\": missing");
  EXPECT_EQ(ParseError([](json& d) { d.erase("yaw_inertia_kg_m2"); }),
            "machine profile key \"yaw_inertia_kg_m2\": missing (null means m*(L^2 + R2^2/2))");
}

TEST(MachineErrors, UnknownKey) {
  EXPECT_EQ(ParseError([](json& d) { d["mass_lb"] = 700; }),
            "machine profile key \"mass_lb\": unknown key");
  EXPECT_EQ(ParseError([](json& d) { d["mortar"]["stifness_n_per_m3"] = 1; }),
            "machine profile key \"mortar.stifness_n_per_m3\": unknown key");
}

TEST(MachineErrors, WrongType) {
  EXPECT_EQ(ParseError([](json& d) { d["mass_kg"] = "heavy"; }),
            "machine profile key \"mass_kg\": must be a number, got string");
  EXPECT_EQ(
      ParseError([](json& d) { d["disc_speed_radps"] = {3.0}; }),
      "machine profile key \"disc_speed_radps\": must be an array of two numbers [left, right]");
}

TEST(MachineErrors, NonFiniteNumber) {
  // JSON has no NaN; an overflowing literal is the way a non-finite number reaches the parser.
  std::string text = MachineToJson(Machine{});
  const auto at = text.find("\"mass_kg\": 350.0");
  ASSERT_NE(at, std::string::npos) << text;
  text.replace(at, 16, "\"mass_kg\": 1e999");
  std::string error;
  EXPECT_FALSE(ParseMachineJson(text, &error));
  EXPECT_EQ(
      error,
      "machine profile key \"mass_kg\": must be a finite number, got one too large for a double");
  // The key path reaches into the mortar object too.
  text = MachineToJson(Machine{});
  text.replace(text.find("\"friction\": 0.3"), 15, "\"friction\": -2e400");
  EXPECT_FALSE(ParseMachineJson(text, &error));
  EXPECT_EQ(error,
            "machine profile key \"mortar.friction\": must be a finite number, got one too large "
            "for a double");
  // NaN is not JSON at all.
  EXPECT_FALSE(ParseMachineJson("{\"mass_kg\": NaN}", &error));
  EXPECT_EQ(error.rfind("machine profile is not valid JSON: ", 0), 0u) << error;
  Machine m;
  m.mortar.friction = std::nan("");
  EXPECT_FALSE(ValidateMachine(m, &error));
  EXPECT_EQ(error, "machine profile key \"mortar.friction\": must be a finite number, got nan");
}

TEST(MachineErrors, NonPositiveMassRadiiInertia) {
  EXPECT_EQ(ParseError([](json& d) { d["mass_kg"] = 0; }),
            "machine profile key \"mass_kg\": must be greater than 0, got 0");
  EXPECT_EQ(ParseError([](json& d) { d["ring_inner_radius_m"] = -0.1; }),
            "machine profile key \"ring_inner_radius_m\": must be greater than 0, got -0.1");
  EXPECT_EQ(ParseError([](json& d) { d["ring_outer_radius_m"] = 0; }),
            "machine profile key \"ring_outer_radius_m\": must be greater than 0, got 0");
  EXPECT_EQ(ParseError([](json& d) { d["disc_half_spacing_m"] = -1; }),
            "machine profile key \"disc_half_spacing_m\": must be greater than 0, got -1");
  EXPECT_EQ(ParseError([](json& d) { d["yaw_inertia_kg_m2"] = -5; }),
            "machine profile key \"yaw_inertia_kg_m2\": must be greater than 0, got -5");
}

TEST(MachineErrors, InnerRadiusNotBelowOuter) {
  EXPECT_EQ(ParseError([](json& d) { d["ring_inner_radius_m"] = 0.45; }),
            "machine profile key \"ring_inner_radius_m\": must be smaller than ring_outer_radius_m "
            "(0.45 >= 0.45)");
  EXPECT_EQ(ParseError([](json& d) { d["ring_inner_radius_m"] = 0.5; }),
            "machine profile key \"ring_inner_radius_m\": must be smaller than ring_outer_radius_m "
            "(0.5 >= 0.45)");
}

TEST(MachineErrors, TiltLimitAtOrBeyondModelLimit) {
  const double theta_max = MaxModelTilt(Machine{}, 1.4e5);
  const std::string error = ParseError([&](json& d) { d["tilt_limit_rad"] = theta_max; });
  EXPECT_EQ(error.rfind("machine profile key \"tilt_limit_rad\": must be below the model's limit "
                        "theta_max = 0.087973 rad (5.04048 deg) for this mortar",
                        0),
            0u)
      << error;
  // A stiffer mortar sinks less, so the same push-rod limit becomes impossible.
  const std::string stiff = ParseError([](json& d) { d["mortar"]["stiffness_n_per_m3"] = 4e5; });
  EXPECT_NE(stiff.find("tilt_limit_rad"), std::string::npos) << stiff;
}

TEST(MachineErrors, DiscSpeedsOfEqualSignOrZero) {
  EXPECT_EQ(ParseError([](json& d) {
              d["disc_speed_radps"] = {3.0, 3.0};
            }),
            "machine profile key \"disc_speed_radps\": the two discs must counter-rotate (speeds "
            "of opposite sign), got 3 and 3");
  EXPECT_EQ(ParseError([](json& d) {
              d["disc_speed_radps"] = {0.0, -3.0};
            }),
            "machine profile key \"disc_speed_radps\": disc speeds must not be zero (a still disc "
            "does not drive)");
}

TEST(MachineErrors, StickRatioAboveOne) {
  EXPECT_EQ(ParseError([](json& d) { d["mortar"]["stick_ratio"] = 1.5; }),
            "machine profile key \"mortar.stick_ratio\": must not exceed 1 (stick zone inside the "
            "contact), got 1.5");
}

TEST(MachineErrors, FileThatCannotBeOpened) {
  std::string error;
  EXPECT_FALSE(ReadMachineFile("/nonexistent/profile.json", &error));
  EXPECT_EQ(error, "/nonexistent/profile.json: cannot open machine profile");
}

// Found by tests/fuzz/machine_reader_fuzz: an unknown key holding a newline ("rtiffness\n...")
// was echoed raw, so the message ran over two lines. Keys are now escaped as JSON writes them.
TEST(MachineErrors, AKeyFromTheFileIsEscapedInTheMessage) {
  std::string error;
  EXPECT_FALSE(ReadMachineFile(
      trowel::testing::SourcePath("tests/data/fuzz/machine_reader_newline_in_key.json"), &error));
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  EXPECT_NE(error.find("\\n"), std::string::npos) << error;
  EXPECT_FALSE(ParseMachineJson(R"({"name": "x", "mass\nkg": 350})", &error));
  EXPECT_EQ(error, R"(machine profile key "mass\nkg": unknown key)");
}

}  // namespace
}  // namespace trowel::dynamics
