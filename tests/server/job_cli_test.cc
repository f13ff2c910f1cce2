// `trowel job` refuses bad job files through the real binary: one line naming the item, exit 1,
// nothing written.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/refusal.h"
#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel {
namespace {

using nlohmann::json;
using testing::SourcePath;
using testing::TempDir;

// The warehouse bay in three zones, one machine: a good job to spoil.
json GoodJob() {
  json zones = json::array();
  for (int i = 0; i < 3; ++i)
    zones.push_back({{"name", "Z" + std::to_string(i + 1)},
                     {"polygon", {{24 * i, 0}, {24 * i + 24, 0}, {24 * i + 24, 48}, {24 * i, 48}}},
                     {"placed_at_s", 3600 * i}});
  return {{"name", "bay"},
          {"site", SourcePath("maps/warehouse_bay.geojson")},
          {"zones", zones},
          {"passes",
           {{{"name", "float"}, {"earliest_s", 7200}, {"latest_s", 12600}},
            {{"name", "trowel"}, {"earliest_s", 10800}, {"latest_s", 18000}}}},
          {"machines",
           {{{"name", "T1"},
             {"profile", nullptr},
             {"entry", {{"x_m", 2}, {"y_m", 2}, {"heading_rad", 0}}}}}},
          {"separation_m", 1.0}};
}

void ExpectJobRefused(const json& job, const std::string& message) {
  TempDir in, out;
  const std::string path = in.Write("job.json", job.dump());
  testing::ExpectRefused(out,
                         {"job", path, "-o", out.File("s.json"), "--svg", out.File("s.svg"),
                          "--gantt", out.File("g.svg")},
                         message, 60.0);
}

TEST(JobCli, RefusesOverlappingZones) {
  json job = GoodJob();
  job["zones"][1]["polygon"] = {{20, 0}, {48, 0}, {48, 48}, {20, 48}};
  ExpectJobRefused(job, "zone 1 (\"Z2\"): overlaps zone 0 (\"Z1\") by 192 m2");
}

TEST(JobCli, RefusesZonesThatLeavePartOfThePourOut) {
  json job = GoodJob();
  job["zones"][2]["polygon"] = {{48, 0}, {70, 0}, {70, 48}, {48, 48}};
  ExpectJobRefused(job, "zones: 96 m2 of the pour (2.78 %) is in no zone");
}

TEST(JobCli, RefusesAZoneOffThePour) {
  json job = GoodJob();
  job["zones"][2]["polygon"] = {{48, 0}, {80, 0}, {80, 48}, {48, 48}};
  ExpectJobRefused(job, "zone 2 (\"Z3\"): 384 m2 of it lies off the pour");
}

TEST(JobCli, RefusesAWindowThatClosesBeforeItOpens) {
  json job = GoodJob();
  job["passes"][1]["latest_s"] = 9000;
  ExpectJobRefused(job, "passes[1] (\"trowel\"): latest_s (9000.000000) is not after earliest_s");
}

TEST(JobCli, RefusesAnEntryOffTheSlab) {
  json job = GoodJob();
  job["machines"][0]["entry"]["x_m"] = -5;
  ExpectJobRefused(job, "machine 0 (\"T1\"): entry (-5, 2) is off the slab");
  job["machines"][0]["entry"]["x_m"] = 0.3;
  ExpectJobRefused(job, "machine 0 (\"T1\"): entry (0.3, 2) is closer than the machine's reach");
}

TEST(JobCli, RefusesAHeadingInDegreesAndNamesTheProfileKeyThatDiffers) {
  json job = GoodJob();
  job["machines"][0]["entry"]["heading_rad"] = 90;
  ExpectJobRefused(job,
                   "entry heading_rad 90 is not within a full turn (2 pi); headings are in "
                   "radians, not degrees");
  job = GoodJob();
  json second = job["machines"][0];
  second["name"] = "T2";
  second["entry"] = {{"x_m", 70}, {"y_m", 46}, {"heading_rad", 3.14159}};
  second["profile"] = {{"name", "paper-reference"},
                       {"mass_kg", 350},
                       {"yaw_inertia_kg_m2", nullptr},
                       {"ring_inner_radius_m", 0.10},
                       {"ring_outer_radius_m", 0.45},
                       {"disc_half_spacing_m", 0.45},
                       {"disc_speed_radps", {3.14159, -3.14159}},
                       {"tilt_limit_rad", 0.0611},
                       {"mortar",
                        {{"stiffness_n_per_m3", 1.4e5},
                         {"friction", 0.30},
                         {"steel_surface_energy_j_per_m2", 0.04},
                         {"mortar_surface_energy_j_per_m2", 0.073},
                         {"asperity_radius_m", 0.005},
                         {"stick_ratio", 1.0}}}};
  job["machines"].push_back(second);
  ExpectJobRefused(job,
                   "machine 1 (\"T2\"): its profile differs from machine 0's in "
                   "disc_speed_radps[0]");
}

TEST(JobCli, NamesAZoneRingFaultAsTheZones) {
  json job = GoodJob();
  job["zones"][0]["polygon"] = {{0, 0}, {24, 48}, {24, 0}, {0, 48}};
  TempDir in, out;
  const std::string path = in.Write("job.json", job.dump());
  const auto r = testing::RunTrowel({"job", path, "-o", out.File("s.json")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("zone 0 (\"Z1\"): polygon: ring 0"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("pour"), std::string::npos) << r.err;
}

TEST(JobCli, RefusesAPlansFolderThatIsNotThere) {
  TempDir in, out;
  const std::string path = in.Write("job.json", GoodJob().dump());
  testing::ExpectRefused(
      out, {"job", path, "-o", out.File("s.json"), "--plans-dir", out.File("no_such_folder")},
      "--plans-dir " + out.File("no_such_folder") + ": no such folder", 30.0);
}

TEST(JobCli, RefusesUnknownAndMissingKeys) {
  json job = GoodJob();
  job["colour"] = "red";
  ExpectJobRefused(job, "unknown key \"colour\"");
  job = GoodJob();
  job["zones"][0]["placed_at"] = 0;
  ExpectJobRefused(job, "zones[0] (\"Z1\"): unknown key \"placed_at\"");
  job = GoodJob();
  job["machines"][0].erase("entry");
  ExpectJobRefused(job, "machines[0] (\"T1\"): missing key \"entry\"");
  job = GoodJob();
  job["options"] = {{"overlap", 0.5}, {"speed", 1}};
  ExpectJobRefused(job, "options: unknown key \"speed\"");
}

TEST(JobCli, RefusesBrokenFilesAndValues) {
  TempDir in, out;
  const std::string path = in.Write("job.json", "{\"site\": ");
  testing::ExpectRefused(out, {"job", path, "-o", out.File("s.json")}, "job.json: not JSON", 30.0);
  json job = GoodJob();
  job["zones"][0]["placed_at_s"] = "noon";
  ExpectJobRefused(job, "zones[0] (\"Z1\"): placed_at_s must be a number");
  job = GoodJob();
  job["zones"][0]["polygon"] = {{0, 0}, {24, 48}, {24, 0}, {0, 48}};
  ExpectJobRefused(job, "zone 0 (\"Z1\"): polygon:");
  job = GoodJob();
  job["site"] = "no_such_site.geojson";
  ExpectJobRefused(job, "no_such_site.geojson");
  job = GoodJob();
  job["machines"][0]["profile"] = {{"name", "x"}};
  ExpectJobRefused(job, "machines[0] (\"T1\"): profile:");
  job = GoodJob();
  job["machines"].push_back(job["machines"][0]);
  ExpectJobRefused(job, "machine 1 (\"T1\"): the name is that of machine 0 too");
}

}  // namespace
}  // namespace trowel
