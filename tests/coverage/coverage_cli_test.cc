// `trowel coverage` run as a user runs it: the real binary on real files.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel::coverage {
namespace {

using nlohmann::json;
using trowel::testing::FileExists;
using trowel::testing::LineCount;
using trowel::testing::ReadFile;
using trowel::testing::RunTrowel;
using trowel::testing::SourcePath;
using trowel::testing::TempDir;

TEST(CoverageCliTest, WritesRegionCellsLanesAndMetrics) {
  TempDir dir;
  const auto run =
      RunTrowel({"coverage", SourcePath("maps/rectangle.geojson"), "--passes", "2", "--angle-deg",
                 "0", "-o", dir.File("plan.json"), "--svg", dir.File("plan.svg")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(LineCount(run.out), 1) << run.out;
  const json out = json::parse(ReadFile(dir.File("plan.json")));
  const json& m = out.at("metrics");
  EXPECT_DOUBLE_EQ(m.at("pour_area_m2").get<double>(), 600.0);
  EXPECT_NEAR(m.at("reachable_area_m2").get<double>() + m.at("edge_band_area_m2").get<double>(),
              600.0, 1e-6);
  EXPECT_EQ(m.at("cell_count").get<int>(), 2);
  EXPECT_EQ(m.at("lane_count").get<int>(), 22 + 33);
  ASSERT_EQ(m.at("lane_coverage_ratio").at("per_pass").size(), 2u);
  for (const json& r : m.at("lane_coverage_ratio").at("per_pass")) EXPECT_GE(r.get<double>(), 0.99);
  EXPECT_GE(m.at("lane_coverage_ratio").at("overall").get<double>(), 0.99);
  ASSERT_EQ(out.at("passes").size(), 2u);
  EXPECT_EQ(out.at("passes")[0].at("lanes").size(), 22u);
  EXPECT_NEAR(out.at("passes")[1].at("sweep_angle_rad").get<double>(), M_PI / 2, 1e-12);
  const json& lane = out.at("passes")[0].at("lanes")[0];
  EXPECT_TRUE(lane.at("start").contains("x_m"));
  EXPECT_EQ(out.at("edge_bands").size(), 4u);
  EXPECT_FALSE(out.at("reachable_region").empty());
  EXPECT_EQ(out.at("options").at("sweep_angle_source"), "given");
  const std::string svg = ReadFile(dir.File("plan.svg"));
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("edge bands"), std::string::npos);
}

TEST(CoverageCliTest, SearchesTheDirectionAndReadsTheMachine) {
  TempDir dir;
  const std::string profile = dir.Write("machine.json", R"({
    "name": "wide-spaced", "mass_kg": 350, "yaw_inertia_kg_m2": null,
    "ring_inner_radius_m": 0.10, "ring_outer_radius_m": 0.45, "disc_half_spacing_m": 0.5,
    "disc_speed_radps": [3.14159, -3.14159], "tilt_limit_rad": 0.0611,
    "mortar": {"stiffness_n_per_m3": 1.4e5, "friction": 0.30, "steel_surface_energy_j_per_m2": 0.04,
               "mortar_surface_energy_j_per_m2": 0.073, "asperity_radius_m": 0.005, "stick_ratio": 1.0}})");
  const auto run = RunTrowel({"coverage", SourcePath("maps/narrow_strip.geojson"), "--machine",
                              profile, "--passes", "1", "-o", dir.File("plan.json")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json out = json::parse(ReadFile(dir.File("plan.json")));
  EXPECT_EQ(out.at("machine"), "wide-spaced");
  EXPECT_NEAR(out.at("footprint").at("gap_width_m").get<double>(), 0.1, 1e-12);
  EXPECT_EQ(out.at("options").at("sweep_angle_source"), "fewest lanes");
  // The walkway runs at 30°: so do its lanes.
  EXPECT_NEAR(out.at("passes")[0].at("sweep_angle_rad").get<double>(), M_PI / 6, 1e-6);
}

void ExpectOneLineErrorAndNoOutput(const std::vector<std::string>& args,
                                   const std::string& message) {
  TempDir dir;
  std::vector<std::string> full = {"coverage"};
  full.insert(full.end(), args.begin(), args.end());
  full.insert(full.end(), {"-o", dir.File("plan.json"), "--svg", dir.File("plan.svg")});
  const auto run = RunTrowel(full);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(LineCount(run.err), 1) << run.err;
  EXPECT_EQ(run.err, "error: " + message + "\n");
  EXPECT_TRUE(dir.Entries().empty()) << "a failed run wrote files";
  EXPECT_FALSE(FileExists(dir.File("plan.json")));
}

TEST(CoverageCliTest, EachBadSiteFailsWithOneLineAndNoFile) {
  const std::pair<const char*, const char*> cases[] = {
      {"not_feature_collection.geojson", "not a GeoJSON FeatureCollection"},
      {"no_pour.geojson", "no feature has role \"pour\""},
      {"two_pours.geojson", "feature 1 (\"bay 2\"): a second pour"},
      {"unknown_role.geojson", "feature 1 (\"C4\"): unknown role \"column\""},
      {"open_ring.geojson", "feature 0 (\"slab\"): ring 0 (outer) is not closed"},
      {"self_intersecting.geojson", "feature 0 (\"bow tie\"): ring 0 (outer) intersects itself"},
      {"hole_outside.geojson", "feature 0 (\"slab\"): ring 1 (hole 1) is outside its outer ring"},
      {"overlapping_holes.geojson", "feature 0 (\"slab\"): holes 1 and 2 overlap"},
      {"too_few_points.geojson", "feature 1 (\"embed E2\"): ring 0 (outer) has fewer than 3"},
      {"nan_coordinate.geojson", "feature 0 (\"slab\"): ring 0 (outer) point 2 has a NaN"},
      {"infinite_coordinate.geojson", "feature 1 (\"column B2\"): point has a NaN or infinite"},
      {"entry_outside.geojson", "feature 1 (\"dock door\"): entry (35, 5) is outside the slab"},
      {"obstacle_outside.geojson", "feature 2 (\"drain D7\"): obstacle lies outside the pour"},
      {"not_json.geojson", "not valid JSON"},
  };
  for (const auto& [fixture, start] : cases) {
    TempDir dir;
    const std::string path = SourcePath(std::string("tests/data/sites/") + fixture);
    const auto run =
        RunTrowel({"coverage", path, "-o", dir.File("plan.json"), "--svg", dir.File("plan.svg")});
    EXPECT_EQ(run.exit_code, 1) << fixture;
    EXPECT_EQ(LineCount(run.err), 1) << run.err;
    EXPECT_EQ(run.err.rfind("error: " + path + ": " + start, 0), 0u) << run.err;
    EXPECT_TRUE(dir.Entries().empty()) << fixture;
  }
}

TEST(CoverageCliTest, BadOptionsFailWithOneLineAndNoFile) {
  const std::string site = SourcePath("maps/rectangle.geojson");
  ExpectOneLineErrorAndNoOutput({site, "--overlap", "1.2"},
                                "--overlap must be in [0, 1), got 1.200000");
  ExpectOneLineErrorAndNoOutput({site, "--passes", "0"}, "--passes must be 1..32, got 0");
  ExpectOneLineErrorAndNoOutput({site, "--machine", "/nonexistent/m.json"},
                                "/nonexistent/m.json: cannot open machine profile");
}

}  // namespace
}  // namespace trowel::coverage
