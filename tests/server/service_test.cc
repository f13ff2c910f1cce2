// The planning service (server/service.cc) through a real `trowel serve` and real gRPC clients:
// each method against the CLI (or the library, for routes) on the same input, every
// bad-input class of docs/formats.md against the CLI's message, limits, deadlines, cancellation,
// concurrent clients, and the Python client of docs/service.md.
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "coverage/region.h"
#include "coverage/site.h"
#include "dynamics/machine.h"
#include "planner/plan.h"
#include "planner/routes.h"
#include "tests/server/client.h"
#include "tests/server/serve_process.h"
#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel {
namespace {

using testing::Connect;
using testing::CoverageRequest;
using testing::MessageFromJsonFile;
using testing::Now;
using testing::PlanDifferences;
using testing::ReadFile;
using testing::RunTrowel;
using testing::ServeProcess;
using testing::SourcePath;
using testing::TempDir;

constexpr double kPi = 3.14159265358979323846;

// The message `trowel` printed on stderr for a failed command, without "error: " and newline.
std::string CliError(const std::vector<std::string>& args) {
  const auto r = RunTrowel(args);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  std::string line = r.err;
  if (line.rfind("error: ", 0) == 0) line = line.substr(7);
  while (!line.empty() && line.back() == '\n') line.pop_back();
  return line;
}

// `text` with the first occurrence of `from` replaced by `to`.
std::string Replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// One server for the tests that need nothing special of it (2 worker slots), started once.
class Service : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    server_ = new ServeProcess(dir_->File("trowel.sock"), {"--threads", "2"});
    ASSERT_TRUE(server_->WaitServing()) << server_->Stderr();
  }
  static void TearDownTestSuite() {
    delete server_;
    delete dir_;
  }
  std::unique_ptr<v1::Planning::Stub> Stub() const {
    return v1::Planning::NewStub(Connect(server_->socket()));
  }
  static TempDir* dir_;
  static ServeProcess* server_;
};
TempDir* Service::dir_ = nullptr;
ServeProcess* Service::server_ = nullptr;

// ---- The CLI's JSON files are messages of the one schema ----

// `trowel coverage -o` writes the CoverageOutput message: the file reads back as one, with no
// key the message lacks (an unknown key fails the parse).
TEST(Files, TheCoverageOutputIsTheCoverageOutputMessage) {
  TempDir dir;
  ASSERT_EQ(RunTrowel({"coverage", SourcePath("maps/deck_with_holes.geojson"), "-o",
                       dir.File("coverage.json")})
                .exit_code,
            0);
  const v1::CoverageOutput out = MessageFromJsonFile<v1::CoverageOutput>(dir.File("coverage.json"));
  const nlohmann::json json = nlohmann::json::parse(ReadFile(dir.File("coverage.json")));
  EXPECT_EQ(out.site(), json["site"]);
  ASSERT_EQ(out.passes_size(), 2);
  EXPECT_EQ(out.metrics().lane_count(), json["metrics"]["lane_count"]);
  EXPECT_TRUE(out.has_sweep_search());
  ASSERT_GT(out.reachable_region_size(), 0);
  EXPECT_GT(out.reachable_region(0).holes_size(), 0);  // the deck's blockouts
  // A ring is a list of [x_m, y_m] pairs.
  const auto& first = out.reachable_region(0).outer().values(0).list_value();
  ASSERT_EQ(first.values_size(), 2);
  EXPECT_EQ(first.values(0).number_value(), json["reachable_region"][0]["outer"][0][0]);
}

// ---- Happy paths: the served answer is the CLI's ----

TEST_F(Service, PlanCoverageStreamsProgressThenTheCliPlan) {
  TempDir dir;
  ASSERT_EQ(RunTrowel({"plan", SourcePath("maps/rectangle.geojson"), "--passes", "1",
                       "--lane-speed-mps", "0.8", "-o", dir.File("cli.json")})
                .exit_code,
            0);
  v1::PlanCoverageRequest request = CoverageRequest("maps/rectangle.geojson");
  request.mutable_options()->mutable_passes()->set_value(1);
  request.mutable_options()->mutable_lane_speed_mps()->set_value(0.8);
  const auto stub = Stub();
  const testing::PlanCall call = testing::PlanCoverage(*stub, request);
  ASSERT_TRUE(call.status.ok()) << call.status.error_message();
  ASSERT_TRUE(call.plan.has_value());
  EXPECT_EQ(call.updates_after_plan, 0);
  ASSERT_FALSE(call.progress.empty());
  for (size_t i = 0; i < call.progress.size(); ++i) {
    EXPECT_GE(call.progress[i].fraction(), 0.0);
    EXPECT_LE(call.progress[i].fraction(), 1.0);
    if (i > 0) {
      EXPECT_GE(call.progress[i].fraction(), call.progress[i - 1].fraction());
    }
  }
  EXPECT_EQ(call.progress.front().stage(), "coverage");
  const v1::Plan cli = MessageFromJsonFile<v1::Plan>(dir.File("cli.json"));
  EXPECT_EQ(PlanDifferences(*call.plan, cli), "");
  EXPECT_GT(call.plan->trajectory_size(), 1000);
}

// A small slab in two zones placed ten minutes apart, its site inline: a job a service can take.
nlohmann::json SmallJob() {
  nlohmann::json site = {
      {"type", "FeatureCollection"},
      {"name", "small"},
      {"features",
       {{{"type", "Feature"},
         {"properties", {{"role", "pour"}}},
         {"geometry",
          {{"type", "Polygon"}, {"coordinates", {{{0, 0}, {16, 0}, {16, 8}, {0, 8}, {0, 0}}}}}}}}}};
  return {
      {"name", "small"},
      {"site", site},
      {"zones",
       {{{"name", "west"}, {"polygon", {{0, 0}, {8, 0}, {8, 8}, {0, 8}}}, {"placed_at_s", 0}},
        {{"name", "east"}, {"polygon", {{8, 0}, {16, 0}, {16, 8}, {8, 8}}}, {"placed_at_s", 600}}}},
      {"passes",
       {{{"name", "float"}, {"earliest_s", 600}, {"latest_s", 3600}},
        {{"name", "trowel"}, {"earliest_s", 900}, {"latest_s", 7200}}}},
      {"machines", {{{"name", "A"}, {"entry", {{"x_m", 1.5}, {"y_m", 1.5}, {"heading_rad", 0}}}}}},
      {"separation_m", 1.0}};
}

// The schedule without its planning times, which differ from run to run.
v1::Schedule WithoutPlanningTimes(v1::Schedule s) {
  s.mutable_metrics()->set_planning_time_s(0.0);
  for (v1::MachineSchedule& m : *s.mutable_machines())
    if (m.has_plan()) m.mutable_plan()->mutable_metrics()->set_planning_time_s(0.0);
  return s;
}

TEST_F(Service, PlanJobStreamsProgressThenTheCliSchedule) {
  TempDir dir;
  const std::string job = SmallJob().dump();
  const std::string path = dir.Write("job.json", job);
  ASSERT_EQ(RunTrowel({"job", path, "-o", dir.File("cli.json")}).exit_code, 0);
  const v1::Schedule cli = MessageFromJsonFile<v1::Schedule>(dir.File("cli.json"));

  const auto stub = Stub();
  grpc::ClientContext context;
  v1::PlanJobRequest request;
  request.set_job_json(job);
  auto reader = stub->PlanJob(&context, request);
  v1::PlanJobUpdate update;
  std::vector<double> fractions;
  std::optional<v1::Schedule> schedule;
  int after = 0;
  while (reader->Read(&update)) {
    if (schedule) ++after;
    if (update.has_schedule())
      schedule = update.schedule();
    else
      fractions.push_back(update.progress().fraction());
  }
  const grpc::Status status = reader->Finish();
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_TRUE(schedule.has_value());
  EXPECT_EQ(after, 0);
  ASSERT_FALSE(fractions.empty());
  for (size_t i = 1; i < fractions.size(); ++i) EXPECT_GE(fractions[i], fractions[i - 1]);
  EXPECT_EQ(schedule->status(), "complete");
  EXPECT_EQ(schedule->assignments_size(), 4);
  std::string differences;
  google::protobuf::util::MessageDifferencer differ;
  differ.ReportDifferencesToString(&differences);
  EXPECT_TRUE(differ.Compare(WithoutPlanningTimes(*schedule), WithoutPlanningTimes(cli)))
      << differences;
}

TEST_F(Service, PlanJobRefusesBadJobsAndPathsNamingTheItem) {
  const auto stub = Stub();
  auto call = [&](const nlohmann::json& job) {
    grpc::ClientContext context;
    v1::PlanJobRequest request;
    request.set_job_json(job.dump());
    auto reader = stub->PlanJob(&context, request);
    v1::PlanJobUpdate update;
    while (reader->Read(&update)) {
    }
    return reader->Finish();
  };
  nlohmann::json job = SmallJob();
  job["zones"][1]["polygon"] = {{6, 0}, {16, 0}, {16, 8}, {6, 8}};
  grpc::Status status = call(job);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("zone 1 (\"east\"): overlaps zone 0 (\"west\")"),
            std::string::npos)
      << status.error_message();
  job = SmallJob();
  job["site"] = "maps/rectangle.geojson";
  status = call(job);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("not a path"), std::string::npos) << status.error_message();
  status = call(nlohmann::json("not a job"));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(Service, PlanCoverageWithoutRotationInPlaceIsTheCliPlan) {
  TempDir dir;
  ASSERT_EQ(RunTrowel({"plan", SourcePath("maps/rectangle.geojson"), "--passes", "1",
                       "--no-rotation-in-place", "-o", dir.File("cli.json")})
                .exit_code,
            0);
  v1::PlanCoverageRequest request = CoverageRequest("maps/rectangle.geojson");
  request.mutable_options()->mutable_passes()->set_value(1);
  request.mutable_options()->mutable_rotation_in_place()->set_value(false);
  const auto stub = Stub();
  const testing::PlanCall call = testing::PlanCoverage(*stub, request);
  ASSERT_TRUE(call.status.ok()) << call.status.error_message();
  ASSERT_TRUE(call.plan.has_value());
  EXPECT_FALSE(call.plan->options().rotation_in_place().value());
  EXPECT_EQ(call.plan->status(), v1::Plan::complete) << call.plan->status_message();
  const v1::Plan cli = MessageFromJsonFile<v1::Plan>(dir.File("cli.json"));
  EXPECT_EQ(PlanDifferences(*call.plan, cli), "");
}

// An incomplete plan is a result, not an error: the call succeeds and the plan says
// "incomplete", with its shortfalls among the issues, as the CLI's file does (which exits 4).
// Without rotation in place the narrow strip is finished to 99.70 % per pass (what its discs
// cannot reach at the corridor's ends is left): asking for 99.9 % per pass (min_coverage) the
// plan is incomplete; asking for the default 99.5 % the same plan is complete.
TEST_F(Service, AnIncompletePlanIsReturnedWithItsStatus) {
  TempDir dir;
  ASSERT_EQ(RunTrowel({"plan", SourcePath("maps/narrow_strip.geojson"), "--no-rotation-in-place",
                       "--min-coverage", "0.999", "-o", dir.File("cli.json")})
                .exit_code,
            4);
  v1::PlanCoverageRequest request = CoverageRequest("maps/narrow_strip.geojson");
  request.mutable_options()->mutable_rotation_in_place()->set_value(false);
  request.mutable_options()->mutable_min_coverage()->set_value(0.999);
  const auto stub = Stub();
  const testing::PlanCall call = testing::PlanCoverage(*stub, request);
  ASSERT_TRUE(call.status.ok()) << call.status.error_message();
  ASSERT_TRUE(call.plan.has_value());
  EXPECT_EQ(call.plan->status(), v1::Plan::incomplete);
  EXPECT_EQ(call.plan->status_message().rfind("incomplete: pass 1 covers 99.", 0), 0u)
      << call.plan->status_message();
  ASSERT_EQ(call.plan->issues_size(), 2);
  EXPECT_NE(call.plan->issues(1).message().find("short of the 99.90 % asked"), std::string::npos)
      << call.plan->issues(1).message();
  EXPECT_DOUBLE_EQ(call.plan->options().min_coverage().value(), 0.999);
  EXPECT_GT(call.plan->metrics().lower_bound_duration_s(), 0.0);
  EXPECT_GT(call.plan->metrics().ideal_duration_s(), call.plan->metrics().duration_s());
  EXPECT_EQ(PlanDifferences(*call.plan, MessageFromJsonFile<v1::Plan>(dir.File("cli.json"))), "");

  request.mutable_options()->mutable_min_coverage()->set_value(0.995);
  const testing::PlanCall lenient = testing::PlanCoverage(*stub, request);
  ASSERT_TRUE(lenient.status.ok()) << lenient.status.error_message();
  ASSERT_TRUE(lenient.plan.has_value());
  EXPECT_EQ(lenient.plan->status(), v1::Plan::complete) << lenient.plan->status_message();
  EXPECT_EQ(lenient.plan->issues_size(), 0);
  EXPECT_EQ(lenient.plan->segments_size(), call.plan->segments_size());
}

// With lanes at 30° to the site's x axis (along the strip, which runs at 30°) the first pass of
// the narrow strip lays no lane across it and is finished by the mop-up, a full turn every reach
// along the strip (measured 99.91 and 99.80 % per pass): the CLI exits 0, and the served plan is
// the same complete plan.
TEST_F(Service, PlanCoverageWithAProfileAndAnAngleIsTheCliPlan) {
  TempDir dir;
  dynamics::Machine heavy;
  heavy.name = "heavier";
  heavy.mass_kg = 420.0;
  const std::string profile = dir.Write("heavy.json", dynamics::MachineToJson(heavy));
  ASSERT_EQ(RunTrowel({"plan", SourcePath("maps/narrow_strip.geojson"), "--machine", profile,
                       "--angle-deg", "30", "-o", dir.File("cli.json")})
                .exit_code,
            0);
  v1::PlanCoverageRequest request = CoverageRequest("maps/narrow_strip.geojson");
  *request.mutable_machine() = MessageFromJsonFile<v1::Machine>(profile);
  request.mutable_options()->mutable_sweep_angle_rad()->set_value(30 * kPi / 180.0);
  const auto stub = Stub();
  const testing::PlanCall call = testing::PlanCoverage(*stub, request);
  ASSERT_TRUE(call.status.ok()) << call.status.error_message();
  ASSERT_TRUE(call.plan.has_value());
  EXPECT_EQ(call.plan->machine().name(), "heavier");
  EXPECT_EQ(call.plan->status(), v1::Plan::complete);
  EXPECT_EQ(PlanDifferences(*call.plan, MessageFromJsonFile<v1::Plan>(dir.File("cli.json"))), "");
}

TEST_F(Service, PlanRouteIsTheLibrarysRoute) {
  const std::string text = ReadFile(SourcePath("maps/warehouse_bay.geojson"));
  std::string error;
  const auto site = coverage::ReadSite(text, &error);
  ASSERT_TRUE(site) << error;
  const dynamics::Machine machine;
  const auto reach = coverage::ReachableRegion(*site, planner::CoverageFootprintOf(machine));
  const planner::RoutePlanner planner(reach.admissible_centres,
                                      planner::RouteOptions::ForMachine(machine));
  const auto stub = Stub();
  struct Query {
    coverage::Pose2 start, goal;
    bool heading_matters;
  };
  for (const Query& q : {Query{{2, 2, 0}, {70, 46, kPi}, true}, Query{{2, 2, 0}, {40, 3, 0}, false},
                         Query{{2, 2, 0}, {-30, 5, 0}, true}}) {
    const planner::Route expected = planner.Plan(q.start, q.goal, q.heading_matters);
    v1::PlanRouteRequest request;
    request.set_site_geojson(text);
    request.mutable_start()->set_x_m(q.start.x_m);
    request.mutable_start()->set_y_m(q.start.y_m);
    request.mutable_start()->set_heading_rad(q.start.heading_rad);
    request.mutable_goal()->set_x_m(q.goal.x_m);
    request.mutable_goal()->set_y_m(q.goal.y_m);
    request.mutable_goal()->set_heading_rad(q.goal.heading_rad);
    request.set_goal_heading_matters(q.heading_matters);
    request.mutable_margin_m()->set_value(0.05);
    grpc::ClientContext context;
    v1::Route route;
    const grpc::Status status = stub->PlanRoute(&context, request, &route);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(route.found(), expected.found);
    EXPECT_EQ(route.message(), expected.message);
    EXPECT_EQ(route.time_s(), expected.time_s);
    EXPECT_EQ(route.length_m(), expected.length_m);
    EXPECT_EQ(route.turn_rad(), expected.turn_rad);
    ASSERT_EQ(route.waypoints_size(), static_cast<int>(expected.waypoints.size()));
    for (int i = 0; i < route.waypoints_size(); ++i) {
      EXPECT_EQ(route.waypoints(i).x_m(), expected.waypoints[i].x_m);
      EXPECT_EQ(route.waypoints(i).y_m(), expected.waypoints[i].y_m);
    }
  }
  // The first goes round columns; the last lies off the slab: a result, not an error.
  EXPECT_TRUE(planner.Plan({2, 2, 0}, {70, 46, kPi}, true).found);
  EXPECT_FALSE(planner.Plan({2, 2, 0}, {-30, 5, 0}, true).found);
}

TEST_F(Service, SimulateIsTheClisSimulation) {
  TempDir dir;
  const std::string commands =
      dir.Write("s.csv",
                "duration_s,theta1_rad,theta2_rad,omega1_radps,omega2_radps\n"
                "3,0.05,-0.05,3.14159,-3.14159\n2.55,-0.026,-0.05,3.14159,-3.14159\n1,0,0,3,-3\n");
  ASSERT_EQ(
      RunTrowel({"simulate", "--commands", commands, "--sample-period-s", "0.1", "--start-x-m", "1",
                 "--start-y-m", "2", "--start-heading-deg", "30", "-o", dir.File("out.csv")})
          .exit_code,
      0);
  v1::SimulateRequest request;
  request.mutable_start()->set_x_m(1);
  request.mutable_start()->set_y_m(2);
  request.mutable_start()->set_heading_rad(30 * (kPi / 180.0));  // as the CLI converts degrees
  request.mutable_sample_period_s()->set_value(0.1);
  for (const auto& [d, t1, t2, w1, w2] : {std::tuple{3.0, 0.05, -0.05, 3.14159, -3.14159},
                                          {2.55, -0.026, -0.05, 3.14159, -3.14159},
                                          {1.0, 0.0, 0.0, 3.0, -3.0}}) {
    v1::HeldCommand* c = request.add_commands();
    c->set_duration_s(d);
    c->set_theta1_rad(t1);
    c->set_theta2_rad(t2);
    c->mutable_omega1_radps()->set_value(w1);
    c->mutable_omega2_radps()->set_value(w2);
  }
  const auto stub = Stub();
  grpc::ClientContext context;
  v1::SimulateResponse response;
  const grpc::Status status = stub->Simulate(&context, request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  // The CLI writes %.10g: the served samples, printed the same way, are its lines.
  std::istringstream csv(ReadFile(dir.File("out.csv")));
  std::string line;
  std::getline(csv, line);  // header
  int row = 0;
  for (; std::getline(csv, line); ++row) {
    ASSERT_LT(row, response.samples_size());
    const v1::SimulatedSample& s = response.samples(row);
    std::string served;
    for (double v : {s.t_s(), s.x_m(), s.y_m(), s.heading_rad(), s.theta1_rad(), s.theta2_rad(),
                     s.omega1_radps(), s.omega2_radps(), s.u_mps(), s.w_mps(), s.omega_radps()}) {
      char buffer[40];
      std::snprintf(buffer, sizeof buffer, "%.10g", v);
      served += (served.empty() ? "" : ",") + std::string(buffer);
    }
    ASSERT_EQ(served, line) << "row " << row;
  }
  EXPECT_EQ(row, response.samples_size());
  EXPECT_GT(row, 60);
}

TEST_F(Service, CalibrateIsTheClisCalibration) {
  TempDir dir;
  // Two tilts from rest: a speed (k) and rise times (μ); tracking noise and two glitches.
  dir.Write("s.csv", "duration_s,theta1_rad,theta2_rad\n8,0.0524,-0.0524\n6,0.0262,-0.0262\n");
  ASSERT_EQ(RunTrowel({"simulate", "--commands", dir.File("s.csv"), "--sample-period-s", "0.1",
                       "--pose-noise-m", "0.01", "--heading-noise-deg", "1", "--outlier-fraction",
                       "0.02", "--seed", "4", "-o", dir.File("run.csv")})
                .exit_code,
            0);
  const auto cli = RunTrowel({"calibrate", dir.File("run.csv"), "-o", dir.File("fitted.json"),
                              "--report", dir.File("report.json")});
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  v1::CalibrateRequest request;
  v1::CalibrationLog* log = request.add_logs();
  log->set_source(dir.File("run.csv"));
  log->set_csv(ReadFile(dir.File("run.csv")));
  const auto stub = Stub();
  grpc::ClientContext context;
  v1::CalibrateResponse response;
  const grpc::Status status = stub->Calibrate(&context, request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  const v1::Machine fitted = MessageFromJsonFile<v1::Machine>(dir.File("fitted.json"));
  EXPECT_EQ(fitted.DebugString(), response.machine().DebugString());
  EXPECT_EQ(response.machine().name(), "paper-reference (calibrated)");
  // The report file is the response's report, field for field, the options in force included.
  const v1::CalibrationReport report =
      MessageFromJsonFile<v1::CalibrationReport>(dir.File("report.json"));
  EXPECT_EQ(report.DebugString(), response.report().DebugString());
  ASSERT_EQ(response.report().estimates_size(), 2);
  EXPECT_EQ(response.report().options().fit_size(), 2);
  EXPECT_EQ(response.report().options().max_iterations(), 200);

  // A fit cut short: the CLI's message, naming the request field where the CLI names its flag.
  const std::string cut_short = CliError(
      {"calibrate", dir.File("run.csv"), "--max-iterations", "1", "-o", dir.File("f.json")});
  ASSERT_NE(cut_short.find("raise --max-iterations"), std::string::npos) << cut_short;
  request.mutable_options()->mutable_max_iterations()->set_value(1);
  grpc::ClientContext short_context;
  const grpc::Status refused = stub->Calibrate(&short_context, request, &response);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(refused.error_message(),
            Replaced(cut_short, "--max-iterations", "options.max_iterations"));
}

// ---- Bad input: INVALID_ARGUMENT with the CLI's message ----

grpc::Status CallPlanCoverage(v1::Planning::Stub& stub, const v1::PlanCoverageRequest& request) {
  return testing::PlanCoverage(stub, request, 30.0).status;
}

grpc::Status CallPlanRoute(v1::Planning::Stub& stub, const v1::PlanRouteRequest& request) {
  grpc::ClientContext context;
  v1::Route route;
  return stub.PlanRoute(&context, request, &route);
}

// Every bad site file of tests/data/sites (one per fault docs/formats.md lists): the CLI's message
// with the path replaced by "site", for coverage and for routes.
TEST_F(Service, EveryBadSiteGetsTheClisMessage) {
  TempDir dir;
  const auto stub = Stub();
  int cases = 0;
  for (const char* name :
       {"not_json", "not_feature_collection", "no_pour", "two_pours", "unknown_role", "open_ring",
        "self_intersecting", "hole_outside", "overlapping_holes", "too_few_points",
        "nan_coordinate", "infinite_coordinate", "entry_outside", "obstacle_outside"}) {
    const std::string path = SourcePath(std::string("tests/data/sites/") + name + ".geojson");
    const std::string expected =
        Replaced(CliError({"plan", path, "-o", dir.File("p.json")}), path, "site");
    ASSERT_EQ(expected.rfind("site: ", 0), 0u) << name << ": " << expected;
    v1::PlanCoverageRequest request;
    request.set_site_geojson(ReadFile(path));
    const grpc::Status status = CallPlanCoverage(*stub, request);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << name;
    EXPECT_EQ(status.error_message(), expected) << name;
    v1::PlanRouteRequest route;
    route.set_site_geojson(ReadFile(path));
    const grpc::Status route_status = CallPlanRoute(*stub, route);
    EXPECT_EQ(route_status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << name;
    EXPECT_EQ(route_status.error_message(), expected) << name;
    ++cases;
  }
  EXPECT_EQ(cases, 14);
}

// A site in longitude/latitude is converted first, where its frame is kept: the reply could not
// say which local frame its coordinates are in.
TEST_F(Service, ASiteInLongitudeAndLatitudeIsSentToTrowelImport) {
  const auto stub = Stub();
  v1::PlanCoverageRequest request;
  request.set_site_geojson(ReadFile(SourcePath("tests/data/gis/warehouse_lonlat.geojson")));
  const grpc::Status status = CallPlanCoverage(*stub, request);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(),
            "site: is GeoJSON in longitude/latitude or with a crs; the service plans sites in "
            "metres: convert it with `trowel import` first");
}

// The rest of an interrupted plan over the service is the CLI's (`trowel resume`), and a bad
// log gets the CLI's message with the request field for the file.
TEST_F(Service, ResumeStreamsProgressThenTheCliRest) {
  TempDir dir;
  const std::string site = SourcePath("maps/rectangle.geojson");
  ASSERT_EQ(RunTrowel({"plan", site, "--passes", "1", "-o", dir.File("plan.json")}).exit_code, 0);
  const std::string plan_json = ReadFile(dir.File("plan.json"));
  const nlohmann::json plan = nlohmann::json::parse(plan_json);
  // The plan's own samples up to a third of its time, as the log.
  std::string csv = "t_s,x_m,y_m,heading_rad,theta1_rad,theta2_rad,omega1_radps,omega2_radps\n";
  double last_t = -1.0;
  for (const auto& q : plan["trajectory"]) {
    const double t = q["t_s"];
    if (t > plan["metrics"]["duration_s"].get<double>() / 3.0) break;
    if (t - last_t < 0.05) continue;
    last_t = t;
    char row[200];
    std::snprintf(row, sizeof row, "%.6f,%.6f,%.6f,%.6f,0,0,10,-10\n", t, q["x_m"].get<double>(),
                  q["y_m"].get<double>(), q["heading_rad"].get<double>());
    csv += row;
  }
  dir.Write("run.csv", csv);
  const auto cli = RunTrowel(
      {"resume", site, dir.File("plan.json"), dir.File("run.csv"), "-o", dir.File("rest.json")});
  ASSERT_EQ(cli.exit_code, 0) << cli.out << cli.err;

  v1::ResumeRequest request;
  request.set_site_geojson(ReadFile(site));
  request.set_plan_json(plan_json);
  request.set_log_csv(csv);
  const auto stub = Stub();
  grpc::ClientContext context;
  auto reader = stub->Resume(&context, request);
  v1::PlanCoverageUpdate update;
  int progress = 0;
  std::optional<v1::Plan> rest;
  while (reader->Read(&update)) {
    if (update.has_progress()) ++progress;
    if (update.has_plan()) rest = update.plan();
  }
  const grpc::Status status = reader->Finish();
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_GT(progress, 0);
  ASSERT_TRUE(rest.has_value());
  EXPECT_TRUE(rest->has_resumed());
  EXPECT_EQ(PlanDifferences(*rest, MessageFromJsonFile<v1::Plan>(dir.File("rest.json"))), "");

  request.set_log_csv(csv + "1e9,1,1,0,0,0,10,-10\n");
  grpc::ClientContext bad_context;
  auto bad = stub->Resume(&bad_context, request);
  while (bad->Read(&update)) {
  }
  const grpc::Status refused = bad->Finish();
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(refused.error_message().find("log_csv line "), std::string::npos)
      << refused.error_message();
  EXPECT_NE(refused.error_message().find("is beyond the plan's end"), std::string::npos);
}

TEST_F(Service, BadProfilesGetTheClisMessage) {
  TempDir dir;
  const auto stub = Stub();
  const std::string good = dynamics::MachineToJson(dynamics::Machine{});
  struct Case {
    const char* name;
    std::string profile;
  };
  auto edit = [&](const std::function<void(nlohmann::ordered_json&)>& change) {
    nlohmann::ordered_json j = nlohmann::ordered_json::parse(good);
    change(j);
    return j.dump();
  };
  const std::vector<Case> cases = {
      {"ring_inner_not_below_outer", edit([](auto& j) { j["ring_inner_radius_m"] = 0.5; })},
      {"negative_mass", edit([](auto& j) { j["mass_kg"] = -1; })},
      {"disc_speeds_same_sign", edit([](auto& j) {
         j["disc_speed_radps"] = {3, 3};
       })},
      {"three_disc_speeds", edit([](auto& j) {
         j["disc_speed_radps"] = {3, -3, 1};
       })},
      {"tilt_beyond_theta_max", edit([](auto& j) { j["tilt_limit_rad"] = 0.5; })},
      {"stick_ratio_above_one", edit([](auto& j) { j["mortar"]["stick_ratio"] = 1.5; })},
      {"no_mortar", edit([](auto& j) { j.erase("mortar"); })},
  };
  for (const Case& c : cases) {
    const std::string path = dir.Write(std::string(c.name) + ".json", c.profile);
    const std::string expected = Replaced(CliError({"plan", SourcePath("maps/rectangle.geojson"),
                                                    "--machine", path, "-o", dir.File("p.json")}),
                                          path, "machine");
    ASSERT_EQ(expected.rfind("machine: machine profile", 0), 0u) << c.name << ": " << expected;
    v1::PlanCoverageRequest request = CoverageRequest("maps/rectangle.geojson");
    *request.mutable_machine() = MessageFromJsonFile<v1::Machine>(path);
    const grpc::Status status = CallPlanCoverage(*stub, request);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.name;
    EXPECT_EQ(status.error_message(), expected) << c.name;
  }
}

// One check of the plan options: the CLI's message names the flag, the service's the request
// field, and the rest is the same words.
TEST_F(Service, BadPlanOptionsAreNamedByTheRequestField) {
  TempDir dir;
  const auto stub = Stub();
  const std::string site = SourcePath("maps/rectangle.geojson");
  struct Case {
    std::vector<std::string> flags;
    std::string field;
    std::function<void(v1::PlanOptions*)> set;
  };
  const std::vector<Case> cases = {
      {{"--overlap", "1.2"},
       "options.overlap",
       [](v1::PlanOptions* o) { o->mutable_overlap()->set_value(1.2); }},
      {{"--overlap", "-0.1"},
       "options.overlap",
       [](v1::PlanOptions* o) { o->mutable_overlap()->set_value(-0.1); }},
      {{"--passes", "0"},
       "options.passes",
       [](v1::PlanOptions* o) { o->mutable_passes()->set_value(0); }},
      {{"--passes", "40"},
       "options.passes",
       [](v1::PlanOptions* o) { o->mutable_passes()->set_value(40); }},
      {{"--lane-speed-mps", "3"},
       "options.lane_speed_mps",
       [](v1::PlanOptions* o) { o->mutable_lane_speed_mps()->set_value(3); }},
      {{"--lane-speed-mps", "-1"},
       "options.lane_speed_mps",
       [](v1::PlanOptions* o) { o->mutable_lane_speed_mps()->set_value(-1); }},
      {{"--min-coverage", "1.5"},
       "options.min_coverage",
       [](v1::PlanOptions* o) { o->mutable_min_coverage()->set_value(1.5); }},
      {{"--clearance-m", "0.6"},
       "options.clearance_m",
       [](v1::PlanOptions* o) { o->mutable_clearance_m()->set_value(0.6); }},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"plan", site, "-o", dir.File("p.json")};
    args.insert(args.end(), c.flags.begin(), c.flags.end());
    const std::string cli = CliError(args);
    ASSERT_EQ(cli.rfind(c.flags[0] + " must be ", 0), 0u) << cli;
    v1::PlanCoverageRequest request = CoverageRequest("maps/rectangle.geojson");
    c.set(request.mutable_options());
    const grpc::Status status = CallPlanCoverage(*stub, request);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.field;
    EXPECT_EQ(status.error_message(), Replaced(cli, c.flags[0], c.field));
  }
  // Options the CLI does not expose are named by their field alike.
  v1::PlanCoverageRequest request = CoverageRequest("maps/rectangle.geojson");
  request.mutable_options()->mutable_sample_period_s()->set_value(0.2);
  const grpc::Status status = CallPlanCoverage(*stub, request);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(),
            "options.sample_period_s must be at most 0.1 s (the plan format, docs/formats.md), "
            "got 0.2");
}

// Every bad log of tests/data/logs (missing column, non-number, time going backwards, empty,
// header only), a tilt beyond θ_max and a bad --fit: the CLI's message, the log's source being
// the path the CLI was given.
TEST_F(Service, BadLogsGetTheClisMessage) {
  TempDir dir;
  const auto stub = Stub();
  dir.Write("steep.csv",
            "t_s,x_m,y_m,heading_rad,theta1_rad,theta2_rad,omega1_radps,omega2_radps\n"
            "0,0,0,0,0.3,-0.3,3.14,-3.14\n0.1,0,0,0,0.3,-0.3,3.14,-3.14\n"
            "0.2,0,0,0,0.3,-0.3,3.14,-3.14\n0.3,0,0,0,0.3,-0.3,3.14,-3.14\n");
  std::vector<std::string> logs;
  for (const char* name :
       {"empty", "header_only", "missing_column", "text_in_number", "time_backwards"})
    logs.push_back(SourcePath(std::string("tests/data/logs/") + name + ".csv"));
  logs.push_back(dir.File("steep.csv"));
  for (const std::string& path : logs) {
    const std::string expected = CliError({"calibrate", path, "-o", dir.File("f.json")});
    EXPECT_NE(expected.find(path), std::string::npos) << expected;
    v1::CalibrateRequest request;
    request.add_logs()->set_source(path);
    request.mutable_logs(0)->set_csv(ReadFile(path));
    grpc::ClientContext context;
    v1::CalibrateResponse response;
    const grpc::Status status = stub->Calibrate(&context, request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << path;
    EXPECT_EQ(status.error_message(), expected) << path;
  }
  // A bad option: the CLI names the flag, the service the request field.
  const std::string run = logs.back();
  const std::string cli = CliError({"calibrate", run, "--fit", "k,xyz", "-o", dir.File("f.json")});
  ASSERT_EQ(cli.rfind("--fit: ", 0), 0u) << cli;
  const std::string expected = Replaced(cli, "--fit", "options.fit");
  v1::CalibrateRequest request;
  request.add_logs()->set_csv(ReadFile(run));
  request.mutable_options()->add_fit("k");
  request.mutable_options()->add_fit("xyz");
  grpc::ClientContext context;
  v1::CalibrateResponse response;
  const grpc::Status status = stub->Calibrate(&context, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), expected);
  v1::CalibrateRequest window = request;
  window.mutable_options()->clear_fit();
  window.mutable_options()->mutable_window_s()->set_value(-1);
  grpc::ClientContext window_context;
  const grpc::Status window_status = stub->Calibrate(&window_context, window, &response);
  EXPECT_EQ(window_status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(window_status.error_message(),
            Replaced(CliError({"calibrate", run, "--window-s", "-1", "-o", dir.File("f.json")}),
                     "--window-s", "options.window_s"));
}

// A bad schedule row: the CLI names the file and line, the service the command's index.
TEST_F(Service, BadCommandsGetTheClisMessage) {
  TempDir dir;
  const auto stub = Stub();
  struct Case {
    double duration_s, theta1_rad, theta2_rad;
  };
  for (const Case& c : {Case{1, 0.5, -0.05}, Case{0, 0.05, -0.05}, Case{1, 0.05, 0.07}}) {
    char row[120];
    std::snprintf(row, sizeof row, "%.17g,%.17g,%.17g\n", c.duration_s, c.theta1_rad, c.theta2_rad);
    const std::string path =
        dir.Write("s.csv", std::string("duration_s,theta1_rad,theta2_rad\n0.5,0,0\n") + row);
    const std::string expected =
        Replaced(CliError({"simulate", "--commands", path, "-o", dir.File("o.csv")}),
                 path + " line 3: ", "commands[1]: ");
    ASSERT_EQ(expected.rfind("commands[1]: ", 0), 0u) << expected;
    v1::SimulateRequest request;
    request.add_commands()->set_duration_s(0.5);
    v1::HeldCommand* bad = request.add_commands();
    bad->set_duration_s(c.duration_s);
    bad->set_theta1_rad(c.theta1_rad);
    bad->set_theta2_rad(c.theta2_rad);
    grpc::ClientContext context;
    v1::SimulateResponse response;
    const grpc::Status status = stub->Simulate(&context, request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(status.error_message(), expected);
  }
  // A number the CSV reader would refuse first reaches the command check in a request.
  {
    v1::SimulateRequest request;
    request.add_commands()->set_duration_s(1);
    request.mutable_commands(0)->set_theta1_rad(NAN);
    grpc::ClientContext context;
    v1::SimulateResponse response;
    const grpc::Status status = stub->Simulate(&context, request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(status.error_message().rfind("commands[0]: theta1_rad", 0), 0u)
        << status.error_message();
  }
  // The step, as `--step-s 0` gets it, named by the request field.
  dir.Write("ok.csv", "duration_s,theta1_rad,theta2_rad\n1,0,0\n");
  const std::string cli = CliError(
      {"simulate", "--commands", dir.File("ok.csv"), "--step-s", "0", "-o", dir.File("o.csv")});
  ASSERT_EQ(cli.rfind("--step-s must be ", 0), 0u) << cli;
  const std::string expected = Replaced(cli, "--step-s", "step_s");
  v1::SimulateRequest request;
  request.add_commands()->set_duration_s(1);
  request.mutable_step_s()->set_value(0);
  grpc::ClientContext context;
  v1::SimulateResponse response;
  const grpc::Status status = stub->Simulate(&context, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), expected);
}

TEST_F(Service, BadRouteQueriesAreInvalidArguments) {
  const auto stub = Stub();
  v1::PlanRouteRequest request;
  request.set_site_geojson(ReadFile(SourcePath("maps/rectangle.geojson")));
  request.mutable_start()->set_x_m(NAN);
  grpc::Status status = CallPlanRoute(*stub, request);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), "start: x_m must be a finite number");
  request.mutable_start()->set_x_m(2);
  request.mutable_margin_m()->set_value(20);
  status = CallPlanRoute(*stub, request);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), "margin_m must be a number in [0, 10) m");
}

// ---- Limits ----

TEST(ServiceLimits, LargeRequestsAndSitesGetResourceExhausted) {
  TempDir dir;
  ServeProcess server(dir.File("s.sock"), {"--max-message-bytes", "65536", "--max-site-area-m2",
                                           "500", "--max-site-vertices", "5"});
  ASSERT_TRUE(server.WaitServing()) << server.Stderr();
  const auto stub = v1::Planning::NewStub(Connect(server.socket()));

  v1::PlanCoverageRequest big = CoverageRequest("maps/rectangle.geojson");
  big.mutable_site_geojson()->append(100000, ' ');
  grpc::Status status = CallPlanCoverage(*stub, big);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(status.error_message().find("larger than max"), std::string::npos)
      << status.error_message();

  status = CallPlanCoverage(*stub, CoverageRequest("maps/rectangle.geojson"));  // 600 m2
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(status.error_message(),
            "site: the pour covers 600.0 m2; this server plans at most 500.0 m2 "
            "(trowel serve --max-site-area-m2)");

  status = CallPlanCoverage(*stub, CoverageRequest("maps/l_shape.geojson"));  // 6 + 32 vertices
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(status.error_message(),
            "site: 38 vertices; this server takes at most 5 (trowel serve --max-site-vertices)");

  v1::SimulateRequest simulate;
  simulate.add_commands()->set_duration_s(1e6);
  grpc::ClientContext context;
  v1::SimulateResponse response;
  status = stub->Simulate(&context, simulate, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(status.error_message(),
            "commands: 1e+08 simulator steps; this server takes at most 5e+06");
  EXPECT_TRUE(server.running()) << "a refused request must not take the server down";
}

// ---- Deadlines, cancellation, concurrency ----

// How long a small route takes when a slot is free: the yardstick for "the slot came back".
double RouteLatency(v1::Planning::Stub& stub) {
  v1::PlanRouteRequest request;
  request.set_site_geojson(ReadFile(SourcePath("maps/rectangle.geojson")));
  request.mutable_start()->set_x_m(2);
  request.mutable_start()->set_y_m(2);
  request.mutable_goal()->set_x_m(25);
  request.mutable_goal()->set_y_m(15);
  const double start = Now();
  grpc::ClientContext context;
  v1::Route route;
  EXPECT_TRUE(stub.PlanRoute(&context, request, &route).ok());
  EXPECT_TRUE(route.found());
  return Now() - start;
}

// With one worker slot a call computes only once the call before it has let go of the slot, so
// each test below ends with a route, which is answered only if the plan before it, cancelled or
// out of time, released the slot. Nothing here is timed: how much work the planner does after a
// cancel is counted in tests/planner/cancellation_test.cc (it stops at its next poll), and how
// long that takes on this machine is a figure of tests/benchmarks/server_benchmark.cc.
class OneSlot : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServeProcess>(dir_.File("one.sock"),
                                             std::vector<std::string>{"--threads", "1"});
    ASSERT_TRUE(server_->WaitServing()) << server_->Stderr();
    stub_ = v1::Planning::NewStub(Connect(server_->socket()));
  }
  TempDir dir_;
  std::unique_ptr<ServeProcess> server_;
  std::unique_ptr<v1::Planning::Stub> stub_;
};

// The bay plans for seconds (two passes), long after a cancel at the start of any stage.
TEST_F(OneSlot, ACoveragePlanCancelledInAnyStageEndsCancelledAndFreesTheSlot) {
  for (const char* stage : {"coverage", "routes", "pass 1", "pass 2"}) {
    bool cancelled = false;
    const testing::PlanCall call =
        testing::PlanCoverage(*stub_, CoverageRequest("maps/warehouse_bay.geojson"), 300.0,
                              [&](const v1::PlanProgress& p, grpc::ClientContext& context) {
                                if (!cancelled && p.stage().rfind(stage, 0) == 0) {
                                  cancelled = true;
                                  context.TryCancel();
                                }
                              });
    EXPECT_TRUE(cancelled) << "no stage " << stage;
    EXPECT_EQ(call.status.error_code(), grpc::StatusCode::CANCELLED) << stage;
    EXPECT_FALSE(call.plan.has_value()) << stage;
    RouteLatency(*stub_);  // the one slot is free again
  }
}

// Four passes on the bay take seconds; the 1 s deadline falls while the planner works (or, on a
// machine too loaded to start it in time, while the call waits: either way DEADLINE_EXCEEDED).
TEST_F(OneSlot, AnExpiredDeadlineEndsThePlanAndFreesTheSlot) {
  v1::PlanCoverageRequest request = CoverageRequest("maps/warehouse_bay.geojson");
  request.mutable_options()->mutable_passes()->set_value(4);
  const testing::PlanCall call = testing::PlanCoverage(*stub_, request, 1.0);
  EXPECT_EQ(call.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_FALSE(call.plan.has_value());
  RouteLatency(*stub_);
}

// A call queued behind a busy slot gives up at its deadline without ever planning; the busy plan
// is still running then (it is cancelled only once the queued call has returned), and after it
// the slot serves the next call.
TEST_F(OneSlot, ACallWaitingForASlotHonoursItsDeadline) {
  std::atomic<bool> has_slot{false}, waited{false};
  testing::PlanCall busy;
  std::thread busy_client([&] {
    busy = testing::PlanCoverage(*stub_, CoverageRequest("maps/warehouse_bay.geojson"), 300.0,
                                 [&](const v1::PlanProgress&, grpc::ClientContext& context) {
                                   has_slot = true;
                                   if (waited) context.TryCancel();
                                 });
  });
  // The plan reports progress only once it holds the one slot.
  for (int i = 0; i < 60000 && !has_slot; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(has_slot);
  const testing::PlanCall waiting =
      testing::PlanCoverage(*stub_, CoverageRequest("maps/narrow_strip.geojson"), 0.5);
  waited = true;
  busy_client.join();
  EXPECT_EQ(waiting.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_TRUE(waiting.progress.empty()) << "it never held the slot";
  EXPECT_EQ(busy.status.error_code(), grpc::StatusCode::CANCELLED) << busy.status.error_message();
  EXPECT_FALSE(busy.plan.has_value());
  RouteLatency(*stub_);
}

TEST_F(Service, SixteenConcurrentClientsAreAllAnswered) {
  TempDir dir;
  ASSERT_EQ(RunTrowel({"plan", SourcePath("maps/narrow_strip.geojson"), "-o", dir.File("cli.json")})
                .exit_code,
            0);
  const v1::Plan expected = MessageFromJsonFile<v1::Plan>(dir.File("cli.json"));
  constexpr int kClients = 16;
  std::vector<std::string> differences(kClients, "not run");
  std::vector<std::thread> clients;
  const double start = Now();
  for (int i = 0; i < kClients; ++i)
    clients.emplace_back([&, i] {
      // Each client has its own channel (its own connection).
      const auto stub = v1::Planning::NewStub(Connect(server_->socket()));
      if (i % 4 == 3) {  // a quarter ask for routes meanwhile
        differences[i] = RouteLatency(*stub) > 0 ? "" : "route failed";
        return;
      }
      const testing::PlanCall call =
          testing::PlanCoverage(*stub, CoverageRequest("maps/narrow_strip.geojson"), 60.0);
      if (!call.status.ok())
        differences[i] = call.status.error_message();
      else if (!call.plan)
        differences[i] = "no plan";
      else
        differences[i] = PlanDifferences(*call.plan, expected);
    });
  for (std::thread& t : clients) t.join();
  std::printf("16 clients (12 plans, 4 routes) answered in %.2f s\n", Now() - start);
  for (int i = 0; i < kClients; ++i) EXPECT_EQ(differences[i], "") << "client " << i;
}

// ---- The Python client (docs/service.md) ----

TEST_F(Service, ThePythonClientSavesTheCliPlan) {
#ifndef TROWEL_PYTHON3
  GTEST_SKIP() << "no python3 with grpc_tools at configure time";
#else
  TempDir dir;
  ASSERT_EQ(RunTrowel({"plan", SourcePath("maps/rectangle.geojson"), "--passes", "1", "--angle-deg",
                       "20", "-o", dir.File("cli.json")})
                .exit_code,
            0);
  const auto r =
      testing::RunProgram({TROWEL_PYTHON3, SourcePath("scripts/plan_client.py"), "--socket",
                           server_->socket(), SourcePath("maps/rectangle.geojson"), "--passes", "1",
                           "--angle-deg", "20", "-o", dir.File("py.json")},
                          {std::string("TROWEL_PY_STUBS=") + TROWEL_PYTHON_STUBS_DIR});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("coverage"), std::string::npos) << r.out;
  EXPECT_EQ(PlanDifferences(MessageFromJsonFile<v1::Plan>(dir.File("py.json")),
                            MessageFromJsonFile<v1::Plan>(dir.File("cli.json"))),
            "");
  // A bad site: the service's message, exit status 1, no file.
  const auto bad = testing::RunProgram(
      {TROWEL_PYTHON3, SourcePath("scripts/plan_client.py"), "--socket", server_->socket(),
       SourcePath("tests/data/sites/two_pours.geojson"), "-o", dir.File("bad.json")},
      {std::string("TROWEL_PY_STUBS=") + TROWEL_PYTHON_STUBS_DIR});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_EQ(bad.err.rfind("error: INVALID_ARGUMENT: site: ", 0), 0u) << bad.err;
  EXPECT_FALSE(testing::FileExists(dir.File("bad.json")));
  // An incomplete plan (the narrow strip without rotation in place, asked for 99.9 %): saved,
  // its two issues printed, exit status 4.
  const auto short_of = testing::RunProgram(
      {TROWEL_PYTHON3, SourcePath("scripts/plan_client.py"), "--socket", server_->socket(),
       SourcePath("maps/narrow_strip.geojson"), "--no-rotation-in-place", "--min-coverage", "0.999",
       "-o", dir.File("short.json")},
      {std::string("TROWEL_PY_STUBS=") + TROWEL_PYTHON_STUBS_DIR});
  EXPECT_EQ(short_of.exit_code, 4) << short_of.out << short_of.err;
  EXPECT_NE(short_of.out.find("not covered: pass 1 covers 99."), std::string::npos) << short_of.out;
  EXPECT_EQ(MessageFromJsonFile<v1::Plan>(dir.File("short.json")).status(), v1::Plan::incomplete);
#endif
}

}  // namespace
}  // namespace trowel
