#include "coverage/site.h"

#include <gtest/gtest.h>

#include <string>

#include "tests/coverage/test_sites.h"
#include "tests/support/run_trowel.h"

namespace trowel::coverage {
namespace {

using trowel::testing::SourcePath;

std::string ErrorOf(const std::string& fixture) {
  std::string error;
  const auto site = ReadSiteFile(SourcePath("tests/data/sites/" + fixture), &error);
  EXPECT_FALSE(site.has_value()) << fixture;
  const std::string prefix = SourcePath("tests/data/sites/" + fixture) + ": ";
  EXPECT_EQ(error.rfind(prefix, 0), 0u) << error;
  return error.substr(std::min(error.size(), prefix.size()));
}

// Every bad input of docs/formats.md, one fixture each, with the message a user sees.
TEST(CoverageSiteTest, BadInputsAreRejectedNamingFeatureAndFault) {
  const std::pair<const char*, const char*> cases[] = {
      {"not_feature_collection.geojson",
       "not a GeoJSON FeatureCollection (top-level \"type\" must be \"FeatureCollection\")"},
      {"no_pour.geojson", "no feature has role \"pour\" (exactly one is required)"},
      {"two_pours.geojson",
       "feature 1 (\"bay 2\"): a second pour (the first is feature 0 (\"bay 1\")); exactly one "
       "feature may have role \"pour\""},
      {"unknown_role.geojson",
       "feature 1 (\"C4\"): unknown role \"column\" (expected pour, obstacle, entry or exit)"},
      {"open_ring.geojson",
       "feature 0 (\"slab\"): ring 0 (outer) is not closed (first point (0, 0) differs from last "
       "point (0, 20))"},
      {"self_intersecting.geojson",
       "feature 0 (\"bow tie\"): ring 0 (outer) intersects itself (edge 0 meets edge 2 at (15, "
       "10))"},
      {"hole_outside.geojson", "feature 0 (\"slab\"): ring 1 (hole 1) is outside its outer ring"},
      {"overlapping_holes.geojson", "feature 0 (\"slab\"): holes 1 and 2 overlap"},
      {"too_few_points.geojson",
       "feature 1 (\"embed E2\"): ring 0 (outer) has fewer than 3 distinct points"},
      {"nan_coordinate.geojson",
       "feature 0 (\"slab\"): ring 0 (outer) point 2 has a NaN or infinite coordinate (NaN)"},
      {"infinite_coordinate.geojson",
       "feature 1 (\"column B2\"): point has a NaN or infinite coordinate (Infinity)"},
      {"entry_outside.geojson", "feature 1 (\"dock door\"): entry (35, 5) is outside the slab"},
      {"obstacle_outside.geojson",
       "feature 2 (\"drain D7\"): obstacle lies outside the pour (it does not overlap the slab)"},
  };
  for (const auto& [fixture, message] : cases) EXPECT_EQ(ErrorOf(fixture), message) << fixture;
}

TEST(CoverageSiteTest, NotJsonSaysWhere) {
  EXPECT_EQ(ErrorOf("not_json.geojson").rfind("not valid JSON: parse error at line 2", 0), 0u);
}

TEST(CoverageSiteTest, MissingFileNamesThePath) {
  std::string error;
  EXPECT_FALSE(ReadSiteFile("/nonexistent/site.geojson", &error));
  EXPECT_EQ(error, "/nonexistent/site.geojson: cannot open file for reading");
}

std::string Collection(const std::string& features) {
  return R"({"type": "FeatureCollection", "name": "t", "features": [)" + features + "]}";
}

const char* kPour =
    R"({"type": "Feature", "properties": {"role": "pour"}, "geometry": {"type": "Polygon",
        "coordinates": [[[0, 0], [0, 20], [30, 20], [30, 0], [0, 0]]]}})";

std::string ErrorOfText(const std::string& text) {
  std::string error;
  EXPECT_FALSE(ReadSite(text, &error).has_value());
  return error;
}

TEST(CoverageSiteTest, PropertyFaultsNameTheFeature) {
  EXPECT_EQ(ErrorOfText(Collection(std::string(kPour) + R"(, {"type": "Feature", "properties":
      {"role": "obstacle", "name": "drain D1"}, "geometry": {"type": "Point", "coordinates": [5, 5]}})")),
            "feature 1 (\"drain D1\"): a Point obstacle needs properties.radius_m");
  EXPECT_EQ(ErrorOfText(Collection(std::string(kPour) + R"(, {"type": "Feature", "properties":
      {"role": "entry"}, "geometry": {"type": "Point", "coordinates": [5, 5]}})")),
            "feature 1: an entry needs properties.heading_rad");
  EXPECT_EQ(ErrorOfText(Collection(std::string(kPour) + R"(, {"type": "Feature", "properties":
      {"role": "obstacle", "name": "C1", "radius_m": 0.2, "clearance_m": -0.1},
      "geometry": {"type": "Point", "coordinates": [5, 5]}})")),
            "feature 1 (\"C1\"): properties.clearance_m must not be negative, got -0.1");
  EXPECT_EQ(ErrorOfText(Collection(std::string(kPour) + R"(, {"type": "Feature", "properties":
      {"name": "x"}, "geometry": {"type": "Point", "coordinates": [5, 5]}})")),
            "feature 1 (\"x\"): properties.role is missing");
  EXPECT_EQ(ErrorOfText(Collection(R"({"type": "Feature", "properties": {"role": "pour"},
      "geometry": {"type": "Point", "coordinates": [5, 5]}})")),
            "feature 0: geometry Point is not allowed for role \"pour\" (expected Polygon)");
}

TEST(CoverageSiteTest, ReadsAPourWithObstaclesAndPoses) {
  std::string error;
  const auto site = ReadSite(Collection(std::string(kPour) + R"(,
      {"type": "Feature", "properties": {"role": "obstacle", "name": "col", "radius_m": 0.25,
       "clearance_m": 0.3}, "geometry": {"type": "Point", "coordinates": [10, 10]}},
      {"type": "Feature", "properties": {"role": "entry", "heading_rad": 1.5},
       "geometry": {"type": "Point", "coordinates": [2, 3]}},
      {"type": "Feature", "properties": {"role": "exit"},
       "geometry": {"type": "Point", "coordinates": [28, 18]}})"),
                             &error);
  ASSERT_TRUE(site) << error;
  EXPECT_EQ(site->name, "t");
  // Given clockwise; stored counter-clockwise, without the closing point.
  EXPECT_EQ(site->pour.outer.points.size(), 4u);
  EXPECT_DOUBLE_EQ(SignedArea(site->pour.outer), 600.0);
  ASSERT_EQ(site->obstacles.size(), 1u);
  EXPECT_TRUE(site->obstacles[0].is_circle());
  EXPECT_DOUBLE_EQ(site->obstacles[0].clearance_m, 0.3);
  ASSERT_TRUE(site->entry);
  EXPECT_DOUBLE_EQ(site->entry->heading_rad, 1.5);
  ASSERT_TRUE(site->exit);
  EXPECT_FALSE(site->exit_heading_rad);
}

TEST(CoverageSiteTest, EveryMapReadsWithAnEntry) {
  for (const std::string& name : testing::MapNames()) {
    const Site site = testing::LoadMap(name);
    EXPECT_TRUE(site.entry) << name;
    EXPECT_FALSE(site.name.empty()) << name;
  }
  const Site bay = testing::LoadMap("warehouse_bay");
  EXPECT_DOUBLE_EQ(Area(bay.pour), 72.0 * 48.0);
  EXPECT_EQ(bay.obstacles.size(), 15u);
  for (const Obstacle& column : bay.obstacles) {
    const Box2 box = Bounds(ObstacleShape(column).outer);
    EXPECT_GE(box.max_x_m - box.min_x_m, 0.4 - 1e-9) << column.name;
    EXPECT_LE(box.max_x_m - box.min_x_m, 0.6 / std::cos(M_PI / kCircleSides) + 1e-9) << column.name;
    EXPECT_GT(column.clearance_m, 0.0);
  }
  EXPECT_EQ(testing::LoadMap("deck_with_holes").pour.holes.size(), 2u);
  EXPECT_GE(testing::LoadMap("curved_edge").pour.outer.points.size(), 40u);
}

TEST(CoverageSiteTest, ValidateSiteChecksSitesBuiltInCode) {
  Site site = testing::SiteFromOuter(testing::Rectangle(0, 0, 10, 10));
  std::string error;
  EXPECT_TRUE(ValidateSite(site, &error)) << error;
  site.entry = Pose2{12, 5, 0};
  EXPECT_FALSE(ValidateSite(site, &error));
  EXPECT_EQ(error, "entry: entry (12, 5) is outside the slab");
  site.entry.reset();
  site.pour.holes.push_back(Ring{{{2, 2}, {2, 12}, {3, 12}}});
  EXPECT_FALSE(ValidateSite(site, &error));
  EXPECT_EQ(error, "pour: ring 1 (hole 1) crosses or touches the outer ring");
}

// Found by tests/fuzz/site_reader_fuzz: a coordinate beyond the range of a double (51e308) made
// the JSON parser throw out_of_range, which the reader did not catch, and the program died.
TEST(CoverageSiteTest, FuzzNumberTooLargeForADoubleIsAnError) {
  std::string error;
  EXPECT_FALSE(
      ReadSiteFile(SourcePath("tests/data/fuzz/site_reader_number_overflow.geojson"), &error));
  EXPECT_NE(error.find("number overflow parsing '51e308': a number too large for a double "
                       "(coordinates must be finite)"),
            std::string::npos)
      << error;
  EXPECT_FALSE(ReadSite(R"({"type": "FeatureCollection", "features": [1e999]})", &error));
  EXPECT_EQ(error,
            "number overflow parsing '1e999': a number too large for a double (coordinates must "
            "be finite)");
}

// Names and roles come from the file; a newline in one must not break the message into lines.
TEST(CoverageSiteTest, NamesAndRolesAreEscapedInMessages) {
  std::string error;
  EXPECT_FALSE(ReadSite(R"({"type": "FeatureCollection", "features": [{"type": "Feature",)"
                        R"( "properties": {"role": "col\numn", "name": "C\n4"}, "geometry":)"
                        R"( {"type": "Point", "coordinates": [1, 1]}}]})",
                        &error));
  EXPECT_EQ(
      error,
      R"(feature 0 ("C\n4"): unknown role "col\numn" (expected pour, obstacle, entry or exit))");
}

std::string Square(double side) {
  const std::string s = std::to_string(side);
  return "[[0, 0], [" + s + ", 0], [" + s + ", " + s + "], [0, " + s + "], [0, 0]]";
}

std::string PourFile(const std::string& rings, const std::string& more = "") {
  return R"({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": )"
         R"({"role": "pour", "name": "slab"}, "geometry": {"type": "Polygon", "coordinates": [)" +
         rings + "]}}" + more + "]}";
}

TEST(CoverageSiteTest, ASiteWiderThanTheExtentLimitIsRefused) {
  std::string error;
  EXPECT_TRUE(ReadSite(PourFile(Square(kMaxSiteExtent_m)), &error)) << error;
  EXPECT_FALSE(ReadSite(PourFile(Square(1e12)), &error));
  EXPECT_EQ(error,
            "feature 0 (\"slab\"): ring 0 (outer) takes the site to 1e+12 m across, beyond the "
            "1000 m limit on a site's width and height");
  // An exit far off a small slab stretches the site as much.
  EXPECT_FALSE(ReadSite(PourFile(Square(10), R"(, {"type": "Feature", "properties": {"role":)"
                                             R"( "exit"}, "geometry": {"type": "Point",)"
                                             R"( "coordinates": [5000, 5]}})"),
                        &error));
  EXPECT_EQ(error,
            "feature 1: takes the site to 5000 m across, beyond the 1000 m limit on a site's "
            "width and height");
  EXPECT_FALSE(ReadSite(PourFile(Square(10), R"(, {"type": "Feature", "properties": {"role":)"
                                             R"( "obstacle", "name": "C1", "radius_m": 0.3,)"
                                             R"( "clearance_m": 5000}, "geometry": {"type":)"
                                             R"( "Point", "coordinates": [5, 5]}})"),
                        &error));
  EXPECT_EQ(error, "feature 1 (\"C1\"): clearance_m 5000 m exceeds the 1000 m limit");
}

TEST(CoverageSiteTest, RingsAndSitesBeyondTheVertexLimitsAreRefused) {
  // A simple ring of n points: a zigzag bottom edge, then the top corners.
  auto zigzag = [](size_t n) {
    std::string ring = "[[0, 0]";
    for (size_t i = 1; i + 2 < n; ++i)
      ring += ", [" + std::to_string(i * 0.01) + ", " + (i % 2 ? "0.005" : "0") + "]";
    const std::string right = std::to_string(n * 0.01);
    return ring + ", [" + right + ", 5], [0, 5], [0, 0]]";
  };
  std::string error;
  EXPECT_TRUE(ReadSite(PourFile(zigzag(kMaxRingVertices)), &error)) << error;
  // The reader stops parsing at the first point too many, before it has read the feature's name.
  for (size_t n : {kMaxRingVertices + 1, size_t{1000000}}) {
    EXPECT_FALSE(ReadSite(PourFile(zigzag(n)), &error)) << n;
    EXPECT_EQ(error,
              "feature 0: ring 0 (outer) has more than 10000 points, beyond the limit of 10000 "
              "vertices a ring may have");
  }
  // Any other array that long is beyond the limits too.
  std::string features = "0";
  for (size_t i = 0; i < kMaxRingVertices + 1; ++i) features += ", 0";
  EXPECT_FALSE(
      ReadSite(R"({"type": "FeatureCollection", "features": [)" + features + "]}", &error));
  EXPECT_EQ(error,
            "an array of more than 10001 entries: beyond what a site within the limits holds "
            "(10000 vertices a ring, 20000 a site)");

  Site site = testing::SiteFromOuter(testing::Rectangle(0, 0, 100, 100));
  for (int i = 0; i < 700; ++i) {
    Obstacle column;
    column.centre = {2.0 + 3 * (i % 30), 2.0 + 3 * (i / 30)};
    column.radius_m = 0.2;
    site.obstacles.push_back(column);
  }
  EXPECT_FALSE(ValidateSite(site, &error));
  EXPECT_EQ(error,
            "obstacle 624: brings the site to 20004 vertices, beyond the limit of 20000 (a round "
            "obstacle counts 32)");
}

}  // namespace
}  // namespace trowel::coverage
