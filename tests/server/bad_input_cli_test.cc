// Bad input through the real `trowel` binary, as a site crew produces it: files cut short or
// left empty, coordinates that are NaN, a slab in the wrong units (10^12 m), an outline exported
// at a million vertices, a simulation asked for a geological age. Every one must be refused
// within 5 s (the program is killed after that, so a hang fails the test) with one line on
// stderr naming the item, exit status 1, and no file written, not even a temporary.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/support/refusal.h"
#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel::server {
namespace {

using trowel::testing::LineCount;
using trowel::testing::ReadFile;
using trowel::testing::RunTrowel;
using trowel::testing::RunTrowelWithin;
using trowel::testing::SourcePath;
using trowel::testing::TempDir;

constexpr double kBound_s = 5.0;

// A refusal within kBound_s (tests/support/refusal.h).
void ExpectRefused(const TempDir& dir, const std::vector<std::string>& args,
                   const std::string& message) {
  trowel::testing::ExpectRefused(dir, args, message, kBound_s);
}

std::string Pour(const std::string& ring, const std::string& more = "") {
  return R"({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": )"
         R"({"role": "pour", "name": "slab"}, "geometry": {"type": "Polygon", "coordinates": [)" +
         ring + "]}}" + more + "]}";
}

// The square [0, side]² as a closed GeoJSON ring.
std::string Square(double side) {
  char ring[200];
  std::snprintf(ring, sizeof ring, "[[0, 0], [%.17g, 0], [%.17g, %.17g], [0, %.17g], [0, 0]]", side,
                side, side, side);
  return ring;
}

// A circle of `vertices` points, radius 50 m: what an outline exported from a CAD curve at too
// fine a tolerance looks like.
std::string Circle(int vertices) {
  std::string ring = "[";
  char point[64];
  for (int i = 0; i <= vertices; ++i) {
    const double a = 2.0 * M_PI * (i % vertices) / vertices;
    std::snprintf(point, sizeof point, "%s[%.6f, %.6f]", i ? ", " : "", 50.0 * std::cos(a),
                  50.0 * std::sin(a));
    ring += point;
  }
  return ring + "]";
}

const char kMachine[] = R"({"name": "paper-reference", "mass_kg": 350, "yaw_inertia_kg_m2": null,
  "ring_inner_radius_m": 0.10, "ring_outer_radius_m": 0.45, "disc_half_spacing_m": 0.45,
  "disc_speed_radps": [3.14159, -3.14159], "tilt_limit_rad": 0.0611,
  "mortar": {"stiffness_n_per_m3": 1.4e5, "friction": 0.30, "steel_surface_energy_j_per_m2": 0.04,
             "mortar_surface_energy_j_per_m2": 0.073, "asperity_radius_m": 0.005,
             "stick_ratio": 1.0}})";

const char kLog[] =
    "t_s,x_m,y_m,heading_rad,theta1_rad,theta2_rad,omega1_radps,omega2_radps\n"
    "0,0,0,0,0.05,-0.05,3.14159,-3.14159\n"
    "0.1,0.011,0,0,0.05,-0.05,3.14159,-3.14159\n"
    "0.2,0.043,0.001,0.002,0.05,-0.05,3.14159,-3.14159\n";

const char kSchedule[] =
    "duration_s,theta1_rad,theta2_rad\n"
    "2,0.05,-0.05\n"
    "1,0,0\n";

// The site commands that read a site file, with their output in `dir`.
std::vector<std::vector<std::string>> SiteCommands(const TempDir& dir, const std::string& site) {
  return {{"plan", site, "-o", dir.File("plan.json"), "--svg", dir.File("plan.svg")},
          {"coverage", site, "-o", dir.File("coverage.json")},
          {"check", site, SourcePath("tests/fuzz/corpus/pipeline/rectangle.geojson")}};
}

TEST(BadInputCli, A10To12MetreSlabIsRefusedByItsExtent) {
  TempDir inputs, dir;
  const std::string site = inputs.Write("huge.geojson", Pour(Square(1e12)));
  for (const auto& args : SiteCommands(dir, site))
    ExpectRefused(
        dir, args,
        "feature 0 (\"slab\"): ring 0 (outer) takes the site to 1e+12 m across, beyond the "
        "1000 m limit");
}

TEST(BadInputCli, AnObstacleFarOffTheSlabIsRefusedByTheExtent) {
  TempDir inputs, dir;
  // A column 1e9 m across overlaps the slab, so only the extent can stop it.
  const std::string site = inputs.Write(
      "far.geojson",
      Pour(Square(20),
           R"(, {"type": "Feature", "properties": {"role": "obstacle", "name": "C1",)"
           R"( "radius_m": 1e9}, "geometry": {"type": "Point", "coordinates": [5, 5]}})"));
  ExpectRefused(dir, {"plan", site, "-o", dir.File("plan.json")},
                "feature 1 (\"C1\"): takes the site to 2e+09 m across, beyond the 1000 m limit");
}

TEST(BadInputCli, NanAndInfiniteCoordinatesAreNamed) {
  TempDir dir;
  for (const auto& args : SiteCommands(dir, SourcePath("tests/data/sites/nan_coordinate.geojson")))
    ExpectRefused(dir, args, "ring 0 (outer) point 2 has a NaN or infinite coordinate (NaN)");
  for (const auto& args :
       SiteCommands(dir, SourcePath("tests/data/sites/infinite_coordinate.geojson")))
    ExpectRefused(dir, args, "has a NaN or infinite coordinate");
  // Found by the site reader's fuzzer: a number beyond a double's range used to kill the program.
  for (const auto& args :
       SiteCommands(dir, SourcePath("tests/data/fuzz/site_reader_number_overflow.geojson")))
    ExpectRefused(dir, args, "number overflow parsing '51e308': a number too large for a double");
}

TEST(BadInputCli, AMillionVertexOutlineIsRefusedByTheRingLimit) {
  TempDir inputs, dir;
  const std::string site = inputs.Write("million.geojson", Pour(Circle(1000000)));
  for (const auto& args : SiteCommands(dir, site))
    ExpectRefused(dir, args,
                  "feature 0: ring 0 (outer) has more than 10000 points, beyond the limit of "
                  "10000 vertices a ring may have");
}

TEST(BadInputCli, TooManyVerticesInAllAreRefusedAtTheFeatureThatPassesTheLimit) {
  TempDir inputs, dir;
  // 700 round columns of 32 sides each on a 100 m square: the 625th brings the site to
  // 4 + 625 · 32 = 20004 vertices.
  std::string columns;
  for (int i = 0; i < 700; ++i)
    columns += R"(, {"type": "Feature", "properties": {"role": "obstacle", "radius_m": 0.2},)"
               R"( "geometry": {"type": "Point", "coordinates": [)" +
               std::to_string(2 + 3 * (i % 30)) + ", " + std::to_string(2 + 3 * (i / 30)) + "]}}";
  const std::string site = inputs.Write("columns.geojson", Pour(Square(100), columns));
  ExpectRefused(dir, {"plan", site, "-o", dir.File("plan.json")},
                "feature 625: brings the site to 20004 vertices, beyond the limit of 20000");
}

TEST(BadInputCli, EmptyFilesAreRefused) {
  TempDir inputs, dir;
  const std::string empty = inputs.Write("empty", "");
  for (const auto& args : SiteCommands(dir, empty)) ExpectRefused(dir, args, "not valid JSON");
  ExpectRefused(dir,
                {"simulate", "--machine", empty, "--theta1-deg", "3", "--theta2-deg", "-3", "-o",
                 dir.File("run.csv")},
                empty + ":");
  ExpectRefused(dir, {"simulate", "--commands", empty, "-o", dir.File("run.csv")}, empty + ":");
  ExpectRefused(dir, {"calibrate", empty, "-o", dir.File("fitted.json")},
                empty + ": empty file (no header row)");
  const std::string site = SourcePath("tests/fuzz/corpus/pipeline/rectangle.geojson");
  ExpectRefused(dir, {"check", site, empty}, empty + ":");
}

// Each input file cut off halfway, as a copy interrupted or a disk filled up leaves it.
TEST(BadInputCli, TruncatedFilesAreRefused) {
  TempDir inputs, dir;
  auto half = [](const std::string& text) { return text.substr(0, text.size() / 2); };
  const std::string bay = ReadFile(SourcePath("maps/warehouse_bay.geojson"));
  const std::string site = inputs.Write("site.geojson", half(bay));
  for (const auto& args : SiteCommands(dir, site)) ExpectRefused(dir, args, "not valid JSON");

  const std::string machine = inputs.Write("machine.json", half(kMachine));
  ExpectRefused(dir,
                {"simulate", "--machine", machine, "--theta1-deg", "3", "--theta2-deg", "-3", "-o",
                 dir.File("run.csv")},
                machine + ":");
  // Cut in the middle of a row: the last row is short of columns.
  const std::string log = inputs.Write("run.csv", std::string(kLog).substr(0, sizeof kLog - 12));
  ExpectRefused(dir, {"calibrate", log, "-o", dir.File("fitted.json")}, log + " line 4");
  const std::string schedule =
      inputs.Write("schedule.csv", std::string(kSchedule).substr(0, sizeof kSchedule - 6));
  ExpectRefused(dir, {"simulate", "--commands", schedule, "-o", dir.File("run.csv")},
                schedule + " line 3");

  // A real plan, cut in half.
  const std::string small = SourcePath("tests/fuzz/corpus/pipeline/rectangle.geojson");
  const auto planned = RunTrowel({"plan", small, "-o", inputs.File("plan.json")});
  ASSERT_EQ(planned.exit_code, 0) << planned.err;
  const std::string plan = inputs.Write("cut.plan.json", half(ReadFile(inputs.File("plan.json"))));
  ExpectRefused(dir, {"check", small, plan}, plan + ":");
}

TEST(BadInputCli, APlanThatWouldTakeDaysToReplayIsRefused) {
  TempDir inputs, dir;
  const std::string small = SourcePath("tests/fuzz/corpus/pipeline/rectangle.geojson");
  const auto planned = RunTrowel({"plan", small, "-o", inputs.File("plan.json")});
  ASSERT_EQ(planned.exit_code, 0) << planned.err;
  // One segment said to last 10^12 s, as a hand edit or a unit slip might leave it.
  std::string text = ReadFile(inputs.File("plan.json"));
  const auto at = text.find("\"duration_s\"", text.find("\"segments\""));
  ASSERT_NE(at, std::string::npos);
  const auto value = text.find(':', at) + 1;
  text.replace(value, text.find_first_of(",}", value) - value, " 1e12");
  const std::string plan = inputs.Write("long.plan.json", text);
  ExpectRefused(dir, {"check", small, plan},
                plan +
                    ": replaying the segments takes 1e+14 simulator steps, beyond the limit "
                    "of 1e+08");
}

// Found by the pipeline fuzzer: an entry where the machine does not fit used to give a plan that
// started with a disc over the slab's edge.
TEST(BadInputCli, AnEntryWhereTheMachineDoesNotFitIsRefused) {
  TempDir dir;
  ExpectRefused(
      dir,
      {"plan", SourcePath("tests/data/fuzz/pipeline_entry_on_the_edge.geojson"), "-o",
       dir.File("plan.json")},
      SourcePath("tests/data/fuzz/pipeline_entry_on_the_edge.geojson") +
          ": feature 1: entry (0, 1) is closer than the machine's reach (L + R2 = 0.9 m)");
}

TEST(BadInputCli, ASimulationBeyondTheStepLimitIsRefused) {
  TempDir dir;
  ExpectRefused(dir,
                {"simulate", "--theta1-deg", "3", "--theta2-deg", "-3", "--duration-s", "1e12",
                 "-o", dir.File("run.csv")},
                "the run needs 1e+14 simulator steps, beyond the limit of 5e+06");
  ExpectRefused(dir,
                {"simulate", "--theta1-deg", "3", "--theta2-deg", "-3", "--duration-s", "20000",
                 "--sample-period-s", "0.01", "-o", dir.File("run.csv")},
                "the run needs 2e+06 samples, beyond the limit of 1e+06");
}

TEST(BadInputCli, ANanInAProfileOrALogIsNamed) {
  TempDir inputs, dir;
  std::string bad_machine = kMachine;
  bad_machine.replace(bad_machine.find("350"), 3, "NaN");
  const std::string machine = inputs.Write("machine.json", bad_machine);
  ExpectRefused(dir,
                {"simulate", "--machine", machine, "--theta1-deg", "3", "--theta2-deg", "-3", "-o",
                 dir.File("run.csv")},
                "mass_kg");
  std::string bad_log = kLog;
  bad_log.replace(bad_log.find("0.011"), 5, "nan");
  const std::string log = inputs.Write("run.csv", bad_log);
  ExpectRefused(dir, {"calibrate", log, "-o", dir.File("fitted.json")}, log + " line 3");
}

// Slips a user makes (found by a first-time user trying the CLI): an output in a folder that is
// not there, refused before any planning; a heading or a lane angle given in degrees; a folder
// given as the site; a slab drawn in longitude and latitude.
TEST(BadInputCli, AnOutputInAMissingFolderIsRefusedBeforePlanning) {
  TempDir dir;
  const std::string missing = dir.File("no_such_folder") + "/path.geojson";
  // A site that planning itself refuses (its entry is where the machine does not fit): the
  // output's fault is named, so it was found before any planning.
  ExpectRefused(dir,
                {"plan", SourcePath("tests/data/fuzz/pipeline_entry_on_the_edge.geojson"), "-o",
                 dir.File("plan.json"), "--geojson", missing},
                missing + ": cannot write there: the folder " + dir.File("no_such_folder") +
                    " does not exist");
  ExpectRefused(dir, {"plan", SourcePath("maps/rectangle.geojson"), "-o", dir.path()},
                dir.path() + ": is a folder, not a file to write");
  ExpectRefused(dir, {"coverage", SourcePath("maps/rectangle.geojson"), "-o", missing},
                missing + ": cannot write there");
}

TEST(BadInputCli, AnglesBeyondAFullTurnAreRefusedAsDegreesInRadians) {
  TempDir inputs, dir;
  const std::string site = inputs.Write(
      "degrees.geojson",
      Pour(Square(20),
           R"(, {"type": "Feature", "properties": {"role": "entry", "name": "gate",)"
           R"( "heading_rad": 90}, "geometry": {"type": "Point", "coordinates": [5, 5]}})"));
  ExpectRefused(dir, {"plan", site, "-o", dir.File("plan.json")},
                "(\"gate\"): heading_rad 90 is not within a full turn (2 pi); headings are in "
                "radians, not degrees");
  for (const char* command : {"plan", "coverage"})
    ExpectRefused(dir,
                  {command, SourcePath("maps/rectangle.geojson"), "-o", dir.File("out.json"),
                   "--angle-deg", "1e300"},
                  "--angle-deg must be within a full turn, [-360, 360] degrees, got 1e+300");
}

TEST(BadInputCli, AFolderGivenAsTheSiteIsNamedSo) {
  TempDir inputs, dir;
  ExpectRefused(dir, {"plan", inputs.path(), "-o", dir.File("plan.json")},
                inputs.path() + ": is a folder, not a file");
  const std::string site = SourcePath("maps/rectangle.geojson");
  ExpectRefused(dir, {"check", site, site},
                site + ": is a GeoJSON FeatureCollection (a site?), not a plan");
}

}  // namespace
}  // namespace trowel::server
