// Properties of `trowel plan` on every site of the corpus (tests/data/real: outlines from public
// sources; tests/data/random: seeded random sites), in both modes, judged by `trowel check`
// through the real binary. The site files are found in the source tree when the program runs; a
// file added there is a new case after the next build (tests/planner/CMakeLists.txt).
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <ostream>
#include <regex>
#include <string>
#include <vector>

#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel {
namespace {

using nlohmann::json;
using testing::ReadFile;
using testing::RunTrowelWithin;
using testing::SourcePath;
using testing::TempDir;

// The margin a plan keeps from edges and obstacles when its options name none (clearance_m).
constexpr double kDefaultMarginM = 0.01;
// A plan of a corpus site that takes longer than this is a hang, not a slow plan.
constexpr double kPlanLimitS = 300.0;

// Sites whose admissible centres are several pieces: parts of the slab joined to the rest only
// where it is narrower than the machine plus its 1 cm clearance, so no drive joins them.
// Measured: osm_atlanta_motel and osm_university_hall_budapest are in pieces at any clearance;
// eth_epfl's neck is wider than the machine but narrower than it with 1 cm to spare on each
// side. Their plans lift the machine from piece to piece (segments of role lift), in both modes.
const char* const kInPieces[] = {"tests/data/real/eth_epfl.geojson",
                                 "tests/data/real/osm_atlanta_motel.geojson",
                                 "tests/data/real/osm_university_hall_budapest.geojson"};

struct Case {
  std::string site;  // relative to the source tree, e.g. tests/data/real/eth_iros.geojson
  bool rotation_in_place = true;
  std::string name;  // gtest name: real_eth_iros_default
};

std::vector<Case> CorpusCases() {
  std::vector<std::string> sites;
  for (const char* dir : {"tests/data/real", "tests/data/random"}) {
    for (const auto& entry : std::filesystem::directory_iterator(SourcePath(dir)))
      if (entry.path().extension() == ".geojson")
        sites.push_back(std::string(dir) + "/" + entry.path().filename().string());
  }
  std::sort(sites.begin(), sites.end());
  std::vector<Case> cases;
  for (const std::string& site : sites) {
    const std::filesystem::path path(site);
    // real_eth_iros; the random sites' names already say random_.
    const std::string dir = path.parent_path().filename().string();
    std::string stem = path.stem().string();
    if (stem.rfind(dir + "_", 0) != 0) stem = dir + "_" + stem;
    for (char& c : stem)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    cases.push_back({site, true, stem + "_default"});
    cases.push_back({site, false, stem + "_no_rotation_in_place"});
  }
  return cases;
}

// What CTest shows after a test's name: the site and the mode, not the struct's bytes.
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.site << (c.rotation_in_place ? "" : " --no-rotation-in-place");
}

class Corpus : public ::testing::TestWithParam<Case> {};

// Must show, on every corpus site and in both modes: a plan is written and is not empty; plan
// exits 0 (or 4, written but incomplete); the independent check passes exactly when plan exited
// 0; no disc touches an edge or obstacle (0 violations, and the smallest clearance at least the
// planned margin less 1 mm); the duration is not below the lower bound; and with rotation in
// place every pass covers at least 99.5 %.
TEST_P(Corpus, PlanIsWholeAndTheCheckAgrees) {
  const Case& c = GetParam();
  TempDir dir;
  const std::string site = SourcePath(c.site);
  const std::string plan_file = dir.File("plan.json");
  std::vector<std::string> args = {"plan", site, "-o", plan_file};
  if (!c.rotation_in_place) args.push_back("--no-rotation-in-place");
  const auto plan_run = RunTrowelWithin(kPlanLimitS, args);
  ASSERT_FALSE(plan_run.timed_out) << "plan ran past " << kPlanLimitS << " s";
  RecordProperty("plan_exit", plan_run.exit_code);
  ASSERT_TRUE(plan_run.exit_code == 0 || plan_run.exit_code == 4)
      << "plan exited " << plan_run.exit_code << ": " << plan_run.err;
  ASSERT_TRUE(testing::FileExists(plan_file)) << plan_run.err;
  const json plan = json::parse(ReadFile(plan_file));
  ASSERT_TRUE(plan.contains("segments") && plan["segments"].is_array());
  EXPECT_GE(plan["segments"].size(), 1u) << "an empty plan";

  const auto check = RunTrowelWithin(kPlanLimitS, {"check", site, plan_file});
  ASSERT_FALSE(check.timed_out);
  RecordProperty("check_exit", check.exit_code);
  EXPECT_EQ(check.exit_code == 0, plan_run.exit_code == 0)
      << "plan exited " << plan_run.exit_code << ", check exited " << check.exit_code << ":\n"
      << check.out << check.err;

  // "ok   contact: 0 violations, smallest disc clearance 0.0200 m" (or FAIL ...); "inf" when
  // the trajectory has no disc position to measure (an empty plan).
  static const std::regex contact(
      R"(contact: (\d+) violations?, smallest disc clearance (-?[0-9.]+|inf) m)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(check.out, m, contact)) << check.out;
  EXPECT_EQ(std::stoi(m[1].str()), 0) << check.out;
  const json& options = plan.value("options", json::object());
  const double margin_m =
      options.contains("clearance_m") ? options["clearance_m"].get<double>() : kDefaultMarginM;
  const double clearance_m = std::stod(m[2].str());
  RecordProperty("min_clearance_m", m[2].str());
  EXPECT_GE(clearance_m, margin_m - 0.001)
      << "a disc comes within " << clearance_m << " m of an edge or obstacle; the margin is "
      << margin_m << " m";

  const json& metrics = plan["metrics"];
  const double duration_s = metrics["duration_s"].get<double>();
  const double lower_bound_s = metrics["lower_bound_duration_s"].get<double>();
  EXPECT_GE(duration_s, lower_bound_s);
  if (lower_bound_s > 0.0)
    RecordProperty("duration_over_lower_bound", std::to_string(duration_s / lower_bound_s));
  const bool in_pieces =
      std::find(std::begin(kInPieces), std::end(kInPieces), c.site) != std::end(kInPieces);
  const int lifts = metrics.value("lift_count", 0);
  if (in_pieces) {
    EXPECT_GE(lifts, 1) << "a slab in pieces planned without a lift";
  } else {
    EXPECT_EQ(lifts, 0) << "a slab in one piece planned with a lift";
  }
  if (c.rotation_in_place) {
    ASSERT_TRUE(metrics.contains("pass_coverage"));
    for (const json& pass : metrics["pass_coverage"])
      EXPECT_GE(pass["coverage_ratio"].get<double>(), 0.995)
          << "pass " << pass["pass"].get<int>() + 1 << " covers "
          << 100.0 * pass["coverage_ratio"].get<double>() << " %";
  }
}

INSTANTIATE_TEST_SUITE_P(Sites, Corpus, ::testing::ValuesIn(CorpusCases()),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return info.param.name;
                         });

}  // namespace
}  // namespace trowel
