// Load test of `trowel serve`: many concurrent clients on the Unix socket of a real server, for a
// bounded time and number of calls, with a mix of routes, coverage plans, simulations and bad
// requests. It checks every answer, not just that one came:
//  - a route must be the library's route for the same query (planner/routes.h), field by field;
//  - a simulation must print, at the CLI's %.10g, the lines `trowel simulate` writes;
//  - a plan must be the plan file `trowel plan` writes for the same site;
//  - a bad request must get its status code (INVALID_ARGUMENT or RESOURCE_EXHAUSTED) and a
//    message naming the fault;
// and it watches the server: alive throughout, its resident memory sampled every 250 ms (flat
// after warm-up), and a clean exit on SIGTERM at the end. It prints counts, errors by kind,
// latency percentiles per method and the server's RSS, and exits 1 on any failure.
//
//   build/tests/load/trowel_serve_load [--clients 32] [--duration-s 60] [--max-calls 100000]
//       [--threads N] [--seed 1]
#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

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

using testing::Now;
using testing::ReadFile;
using testing::RunTrowel;
using testing::SourcePath;
using testing::TempDir;

constexpr double kPi = 3.14159265358979323846;
constexpr double kCallDeadline_s = 60.0;

// ---- The requests and their expected answers, made once before the load starts ----

struct RouteCase {
  v1::PlanRouteRequest request;
  planner::Route expected;
};

struct SimulateCase {
  v1::SimulateRequest request;
  std::vector<std::string> expected_lines;  // the CLI's CSV rows, header left out
};

struct PlanCase {
  v1::PlanCoverageRequest request;
  v1::Plan expected;  // the CLI's plan file
};

// A request the server must refuse with `code` and a message containing `message`.
struct BadCase {
  std::string name;
  grpc::StatusCode code;
  std::string message;
  std::function<grpc::Status(v1::Planning::Stub&, grpc::ClientContext&, std::string*)> call;
};

struct Cases {
  std::vector<RouteCase> routes;
  std::vector<SimulateCase> simulations;
  std::vector<PlanCase> plans;
  std::vector<BadCase> bad;
};

[[noreturn]] void Fatal(const std::string& what) {
  std::fprintf(stderr, "serve_load: %s\n", what.c_str());
  std::exit(1);
}

v1::Pose2 PoseMessage(const coverage::Pose2& p) {
  v1::Pose2 m;
  m.set_x_m(p.x_m);
  m.set_y_m(p.y_m);
  m.set_heading_rad(p.heading_rad);
  return m;
}

std::vector<RouteCase> MakeRoutes() {
  // The L-shaped slab with its column: routes round the corner and the column, one goal off
  // the slab (a result with found = false, not an error).
  const std::string text = ReadFile(SourcePath("maps/l_shape.geojson"));
  std::string error;
  const auto site = coverage::ReadSite(text, &error);
  if (!site) Fatal("maps/l_shape.geojson: " + error);
  const dynamics::Machine machine;
  const auto reach = coverage::ReachableRegion(*site, planner::CoverageFootprintOf(machine));
  const planner::RoutePlanner planner(reach.admissible_centres,
                                      planner::RouteOptions::ForMachine(machine));
  struct Query {
    coverage::Pose2 start, goal;
    bool heading_matters;
  };
  // The slab is [0, 40] x [0, 12] joined with [0, 16] x [0, 30]; the column stands at (8, 20).
  const std::vector<Query> queries = {
      {{3, 3, 0}, {37, 9, kPi}, true},  {{3, 3, 0}, {8, 27, 0}, false},
      {{13, 27, 1}, {36, 4, 2}, true},  {{20, 6, 0}, {4, 15, -1}, true},
      {{3, 3, 0}, {-20, 15, 0}, false},
  };
  std::vector<RouteCase> cases;
  for (const Query& q : queries) {
    RouteCase c;
    c.request.set_site_geojson(text);
    *c.request.mutable_start() = PoseMessage(q.start);
    *c.request.mutable_goal() = PoseMessage(q.goal);
    c.request.set_goal_heading_matters(q.heading_matters);
    c.request.mutable_margin_m()->set_value(0.05);
    c.expected = planner.Plan(q.start, q.goal, q.heading_matters);
    cases.push_back(std::move(c));
  }
  return cases;
}

std::vector<std::string> CsvRows(const std::string& text) {
  std::vector<std::string> rows;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) rows.push_back(line);
  return rows;
}

std::vector<SimulateCase> MakeSimulations(const TempDir& dir) {
  struct Held {
    double duration_s, theta1_rad, theta2_rad;
  };
  const std::vector<std::vector<Held>> schedules = {
      {{4, 0.05, -0.05}, {2, 0, 0}},                       // the paper's line, then coast
      {{3, -0.026, -0.052}},                               // the paper's arc
      {{1.5, 0.04, 0.04}, {2.5, 0.05, -0.03}, {1, 0, 0}},  // spin, arc, stop
  };
  std::vector<SimulateCase> cases;
  for (size_t k = 0; k < schedules.size(); ++k) {
    std::string csv = "duration_s,theta1_rad,theta2_rad\n";
    SimulateCase c;
    c.request.mutable_sample_period_s()->set_value(0.05);
    c.request.mutable_start()->set_x_m(1.0 + k);
    c.request.mutable_start()->set_y_m(2.0);
    for (const Held& held : schedules[k]) {
      char row[120];
      std::snprintf(row, sizeof row, "%.17g,%.17g,%.17g\n", held.duration_s, held.theta1_rad,
                    held.theta2_rad);
      csv += row;
      v1::HeldCommand* command = c.request.add_commands();
      command->set_duration_s(held.duration_s);
      command->set_theta1_rad(held.theta1_rad);
      command->set_theta2_rad(held.theta2_rad);
    }
    const std::string name = "s" + std::to_string(k);
    const auto run = RunTrowel({"simulate", "--commands", dir.Write(name + ".csv", csv),
                                "--sample-period-s", "0.05", "--start-x-m", std::to_string(1.0 + k),
                                "--start-y-m", "2", "-o", dir.File(name + ".out.csv")});
    if (run.exit_code != 0) Fatal("trowel simulate: " + run.err);
    c.expected_lines = CsvRows(ReadFile(dir.File(name + ".out.csv")));
    cases.push_back(std::move(c));
  }
  return cases;
}

std::vector<PlanCase> MakePlans(const TempDir& dir) {
  std::vector<PlanCase> cases;
  for (const char* site : {"tests/fuzz/corpus/pipeline/rectangle.geojson",
                           "tests/fuzz/corpus/pipeline/column.geojson"}) {
    PlanCase c;
    c.request = testing::CoverageRequest(site);
    const std::string out = dir.File("plan" + std::to_string(cases.size()) + ".json");
    const auto run = RunTrowel({"plan", SourcePath(site), "-o", out});
    if (run.exit_code != 0) Fatal(std::string("trowel plan ") + site + ": " + run.err);
    const auto status = google::protobuf::util::JsonStringToMessage(ReadFile(out), &c.expected);
    if (!status.ok()) Fatal(out + ": " + std::string(status.message()));
    cases.push_back(std::move(c));
  }
  return cases;
}

std::string Square(double side) {
  std::ostringstream s;
  s.precision(17);
  s << R"({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": )"
    << R"({"role": "pour", "name": "slab"}, "geometry": {"type": "Polygon", "coordinates": )"
    << "[[[0, 0], [" << side << ", 0], [" << side << ", " << side << "], [0, " << side
    << "], [0, 0]]]}}]}";
  return s.str();
}

std::vector<BadCase> MakeBadRequests() {
  using Code = grpc::StatusCode;
  std::vector<BadCase> bad;
  auto plan = [](const std::string& site) {
    return [site](v1::Planning::Stub& stub, grpc::ClientContext& context, std::string*) {
      v1::PlanCoverageRequest request;
      request.set_site_geojson(site);
      auto reader = stub.PlanCoverage(&context, request);
      v1::PlanCoverageUpdate update;
      while (reader->Read(&update)) {
      }
      return reader->Finish();
    };
  };
  auto route = [](const std::string& site, double start_x_m) {
    return [site, start_x_m](v1::Planning::Stub& stub, grpc::ClientContext& context, std::string*) {
      v1::PlanRouteRequest request;
      request.set_site_geojson(site);
      request.mutable_start()->set_x_m(start_x_m);
      request.mutable_start()->set_y_m(2);
      request.mutable_goal()->set_x_m(5);
      request.mutable_goal()->set_y_m(3);
      v1::Route response;
      return stub.PlanRoute(&context, request, &response);
    };
  };
  auto simulate = [](double duration_s, double theta1_rad) {
    return [duration_s, theta1_rad](v1::Planning::Stub& stub, grpc::ClientContext& context,
                                    std::string*) {
      v1::SimulateRequest request;
      v1::HeldCommand* c = request.add_commands();
      c->set_duration_s(duration_s);
      c->set_theta1_rad(theta1_rad);
      c->set_theta2_rad(-0.05);
      v1::SimulateResponse response;
      return stub.Simulate(&context, request, &response);
    };
  };
  const std::string bay = ReadFile(SourcePath("maps/warehouse_bay.geojson"));
  const std::string small = ReadFile(SourcePath("tests/fuzz/corpus/pipeline/rectangle.geojson"));
  const std::string crossed =  // a bow tie
      R"({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": )"
      R"({"role": "pour"}, "geometry": {"type": "Polygon", "coordinates": )"
      R"([[[0, 0], [10, 10], [10, 0], [0, 10], [0, 0]]]}}]})";
  // A 100 000-vertex outline (~2.5 MB): under the message limit, beyond the ring limit.
  std::string fine = R"({"type": "FeatureCollection", "features": [{"type": "Feature", )"
                     R"("properties": {"role": "pour"}, "geometry": {"type": "Polygon", )"
                     R"("coordinates": [[)";
  for (int i = 0; i <= 100000; ++i) {
    const double a = 2.0 * kPi * (i % 100000) / 100000;
    char p[64];
    std::snprintf(p, sizeof p, "%s[%.5f, %.5f]", i ? ", " : "", 50 * std::cos(a), 50 * std::sin(a));
    fine += p;
  }
  fine += "]]}}]}";

  bad.push_back({"plan: site cut short", Code::INVALID_ARGUMENT, "site: not valid JSON",
                 plan(bay.substr(0, bay.size() / 2))});
  bad.push_back({"plan: bow-tie pour", Code::INVALID_ARGUMENT, "intersects itself", plan(crossed)});
  bad.push_back({"plan: 10^12 m slab", Code::INVALID_ARGUMENT, "beyond the 1000 m limit",
                 plan(Square(1e12))});
  bad.push_back({"plan: 200 m square (area limit)", Code::RESOURCE_EXHAUSTED, "--max-site-area-m2",
                 plan(Square(200))});
  bad.push_back({"plan: 10^5-vertex outline", Code::INVALID_ARGUMENT,
                 "beyond the limit of 10000 vertices", plan(fine)});
  bad.push_back({"route: NaN start", Code::INVALID_ARGUMENT, "start: x_m must be a finite number",
                 route(small, std::nan(""))});
  bad.push_back(
      {"route: empty site", Code::INVALID_ARGUMENT, "site: not valid JSON", route("", 1)});
  bad.push_back({"simulate: tilt beyond the push-rod limit", Code::INVALID_ARGUMENT, "commands[0]",
                 simulate(2, 0.5)});
  bad.push_back(
      {"simulate: 10^12 s", Code::RESOURCE_EXHAUSTED, "simulator steps", simulate(1e12, 0.05)});
  bad.push_back({"calibrate: empty log", Code::INVALID_ARGUMENT, "run.csv: empty file",
                 [](v1::Planning::Stub& stub, grpc::ClientContext& context, std::string*) {
                   v1::CalibrateRequest request;
                   v1::CalibrationLog* log = request.add_logs();
                   log->set_source("run.csv");
                   log->set_csv("");
                   v1::CalibrateResponse response;
                   return stub.Calibrate(&context, request, &response);
                 }});
  return bad;
}

// ---- Checking answers ----

std::string RouteDifference(const v1::Route& got, const planner::Route& expected) {
  if (got.found() != expected.found) return "found differs";
  if (got.message() != expected.message) return "message differs";
  if (got.time_s() != expected.time_s) return "time_s differs";
  if (got.length_m() != expected.length_m) return "length_m differs";
  if (got.turn_rad() != expected.turn_rad) return "turn_rad differs";
  if (got.waypoints_size() != static_cast<int>(expected.waypoints.size()))
    return "waypoint count differs";
  for (int i = 0; i < got.waypoints_size(); ++i)
    if (got.waypoints(i).x_m() != expected.waypoints[i].x_m ||
        got.waypoints(i).y_m() != expected.waypoints[i].y_m)
      return "waypoint " + std::to_string(i) + " differs";
  return "";
}

std::string SimulationDifference(const v1::SimulateResponse& got,
                                 const std::vector<std::string>& expected) {
  if (got.samples_size() != static_cast<int>(expected.size()))
    return "sample count " + std::to_string(got.samples_size()) + " vs the CLI's " +
           std::to_string(expected.size());
  for (int row = 0; row < got.samples_size(); ++row) {
    const v1::SimulatedSample& s = got.samples(row);
    std::string line;
    for (double v : {s.t_s(), s.x_m(), s.y_m(), s.heading_rad(), s.theta1_rad(), s.theta2_rad(),
                     s.omega1_radps(), s.omega2_radps(), s.u_mps(), s.w_mps(), s.omega_radps()}) {
      char buffer[40];
      std::snprintf(buffer, sizeof buffer, "%.10g", v);
      line += (line.empty() ? "" : ",") + std::string(buffer);
    }
    if (line != expected[row]) return "row " + std::to_string(row) + " differs from the CLI's";
  }
  return "";
}

grpc::ClientContext* WithDeadline(grpc::ClientContext* context) {
  context->set_deadline(std::chrono::system_clock::now() +
                        std::chrono::seconds(static_cast<int>(kCallDeadline_s)));
  return context;
}

// ---- The run ----

enum Method { kRoute, kSimulate, kPlan, kBad, kMethods };
const char* const kMethodNames[] = {"route", "simulate", "plan", "bad request"};

struct Tally {
  std::mutex mutex;
  std::vector<double> latency_s[kMethods];
  std::map<std::string, long> errors;  // by kind
  long wrong_answers = 0;
  std::map<std::string, long> bad_by_case;

  void Record(Method method, double latency_s, const std::string& error) {
    std::lock_guard<std::mutex> lock(mutex);
    latency_s_of(method).push_back(latency_s);
    if (!error.empty()) {
      ++errors[std::string(kMethodNames[method]) + ": " + error];
      ++wrong_answers;
    }
  }
  std::vector<double>& latency_s_of(Method m) { return latency_s[m]; }
};

long ReadRssKib(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(std::ceil(q * v.size())) - 1);
  return v[i];
}

struct Options {
  int clients = 32;
  double duration_s = 60.0;
  long max_calls = 100000;
  int threads = 0;  // 0: the server's default (one per core)
  unsigned seed = 1;
};

int Run(const Options& options) {
  TempDir dir;
  std::printf("preparing the expected answers through the CLI and the library...\n");
  Cases cases;
  cases.routes = MakeRoutes();
  cases.simulations = MakeSimulations(dir);
  cases.plans = MakePlans(dir);
  cases.bad = MakeBadRequests();

  std::vector<std::string> extra;
  if (options.threads > 0) extra = {"--threads", std::to_string(options.threads)};
  testing::ServeProcess server(dir.File("trowel.sock"), extra);
  if (!server.WaitServing()) Fatal("the server did not come up: " + server.Stderr());
  std::printf("server pid %d on unix:%s; %d clients for %.0f s (at most %ld calls)\n", server.pid(),
              server.socket().c_str(), options.clients, options.duration_s, options.max_calls);

  Tally tally;
  std::atomic<long> calls{0};
  std::atomic<bool> stop{false};
  const double start = Now();

  // Resident memory of the server, every 250 ms, with the time since start.
  std::vector<std::pair<double, long>> rss;
  std::thread sampler([&] {
    while (!stop) {
      rss.emplace_back(Now() - start, ReadRssKib(server.pid()));
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
  });

  auto client = [&](int id) {
    // Each client its own channel, as separate programs would have.
    auto stub = v1::Planning::NewStub(testing::Connect(server.socket()));
    std::mt19937 random(options.seed * 1000 + id);
    // The mix: 35 % routes, 30 % simulations, 10 % coverage plans, 25 % bad requests.
    std::discrete_distribution<int> pick({35, 30, 10, 25});
    while (Now() - start < options.duration_s && calls.fetch_add(1) < options.max_calls) {
      const Method method = static_cast<Method>(pick(random));
      grpc::ClientContext context;
      WithDeadline(&context);
      const double t0 = Now();
      std::string error;
      switch (method) {
        case kRoute: {
          const RouteCase& c = cases.routes[random() % cases.routes.size()];
          v1::Route route;
          const grpc::Status status = stub->PlanRoute(&context, c.request, &route);
          error = status.ok() ? RouteDifference(route, c.expected)
                              : "status " + std::to_string(status.error_code()) + " " +
                                    status.error_message();
          break;
        }
        case kSimulate: {
          const SimulateCase& c = cases.simulations[random() % cases.simulations.size()];
          v1::SimulateResponse response;
          const grpc::Status status = stub->Simulate(&context, c.request, &response);
          error = status.ok() ? SimulationDifference(response, c.expected_lines)
                              : "status " + std::to_string(status.error_code()) + " " +
                                    status.error_message();
          break;
        }
        case kPlan: {
          const PlanCase& c = cases.plans[random() % cases.plans.size()];
          const testing::PlanCall call = testing::PlanCoverage(*stub, c.request, kCallDeadline_s);
          if (!call.status.ok())
            error = "status " + std::to_string(call.status.error_code()) + " " +
                    call.status.error_message();
          else if (!call.plan)
            error = "no plan in the stream";
          else if (call.updates_after_plan > 0)
            error = "updates after the plan";
          else if (!testing::PlanDifferences(*call.plan, c.expected).empty())
            error = "plan differs from the CLI's";
          break;
        }
        case kBad: {
          const BadCase& c = cases.bad[random() % cases.bad.size()];
          const grpc::Status status = c.call(*stub, context, nullptr);
          if (status.error_code() != c.code)
            error = c.name + ": status " + std::to_string(status.error_code()) + " (expected " +
                    std::to_string(c.code) + ") " + status.error_message().substr(0, 200);
          else if (status.error_message().find(c.message) == std::string::npos)
            error = c.name + ": message without \"" + c.message +
                    "\": " + status.error_message().substr(0, 200);
          std::lock_guard<std::mutex> lock(tally.mutex);
          ++tally.bad_by_case[c.name];
          break;
        }
        case kMethods:
          break;
      }
      tally.Record(method, Now() - t0, error);
    }
  };
  std::vector<std::thread> clients;
  for (int i = 0; i < options.clients; ++i) clients.emplace_back(client, i);
  for (std::thread& t : clients) t.join();
  const double elapsed_s = Now() - start;
  const bool alive = server.running();
  const int health = testing::HealthStatus(testing::Connect(server.socket()));
  stop = true;
  sampler.join();
  server.Signal(SIGTERM);
  const int exit_status = server.WaitExit(30.0);

  // ---- Report ----
  bool ok = true;
  long total = 0;
  std::printf("\n%d clients, %.1f s\n", options.clients, elapsed_s);
  std::printf("%-12s %8s %10s %10s %10s %10s\n", "method", "calls", "p50 ms", "p99 ms", "max ms",
              "calls/s");
  for (int m = 0; m < kMethods; ++m) {
    const auto& v = tally.latency_s[m];
    total += static_cast<long>(v.size());
    std::printf("%-12s %8zu %10.1f %10.1f %10.1f %10.1f\n", kMethodNames[m], v.size(),
                1e3 * Percentile(v, 0.5), 1e3 * Percentile(v, 0.99), 1e3 * Percentile(v, 1.0),
                v.size() / elapsed_s);
    if (v.empty()) {
      std::printf("  no %s calls were made\n", kMethodNames[m]);
      ok = false;
    }
  }
  std::printf("all          %8ld\n", total);
  std::printf(
      "bad requests by case (each rejected with its status and message unless listed "
      "under errors):\n");
  for (const auto& [name, count] : tally.bad_by_case)
    std::printf("  %-45s %6ld\n", name.c_str(), count);
  std::printf("wrong answers or statuses: %ld\n", tally.wrong_answers);
  for (const auto& [kind, count] : tally.errors) std::printf("  %6ld x %s\n", count, kind.c_str());
  if (tally.wrong_answers > 0) ok = false;

  // Memory: warm-up is the first quarter of the run (allocator arenas, route-planner cache).
  long peak = 0, warm = -1, final_rss = rss.empty() ? -1 : rss.back().second, peak_after = 0;
  for (const auto& [t, kib] : rss) {
    peak = std::max(peak, kib);
    if (t >= 0.25 * elapsed_s) {
      if (warm < 0) warm = kib;
      peak_after = std::max(peak_after, kib);
    }
  }
  std::printf(
      "server RSS: %.1f MiB after warm-up (%.0f s), peak %.1f MiB (%.1f MiB after "
      "warm-up), final %.1f MiB; %zu samples\n",
      warm / 1024.0, 0.25 * elapsed_s, peak / 1024.0, peak_after / 1024.0, final_rss / 1024.0,
      rss.size());
  std::printf("server RSS every 10 s (MiB):");
  double next_t = 0.0;
  for (const auto& [t, kib] : rss)
    if (t >= next_t) {
      std::printf(" %.0f", kib / 1024.0);
      next_t += 10.0;
    }
  std::printf("\n");
  // Flat: the mean of the last quarter within 10 % (or 32 MiB) of the mean of the second, once
  // warm. Means, not single samples: RSS swings by tens of MiB with the plans in flight.
  auto mean_between = [&](double from, double to) {
    double sum = 0.0;
    int n = 0;
    for (const auto& [t, kib] : rss)
      if (t >= from * elapsed_s && t < to * elapsed_s) {
        sum += kib;
        ++n;
      }
    return n ? sum / n : 0.0;
  };
  const double warm_mean = mean_between(0.25, 0.5), late_mean = mean_between(0.75, 1.01);
  const double allowed = std::max(warm_mean / 10.0, 32.0 * 1024.0);
  const bool flat = warm_mean > 0.0 && late_mean - warm_mean <= allowed;
  std::printf(
      "memory after warm-up: %s (mean %.1f MiB in the second quarter, %.1f MiB in the "
      "last; allowed growth %.1f MiB)\n",
      flat ? "flat" : "GROWING", warm_mean / 1024.0, late_mean / 1024.0, allowed / 1024.0);
  if (!flat) ok = false;

  std::printf("server alive at the end: %s, health %d, exit status after SIGTERM %d\n",
              alive ? "yes" : "NO", health, exit_status);
  if (!alive || health != 1 || exit_status != 0) ok = false;
  std::printf("%s\n", ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}

}  // namespace
}  // namespace trowel

int main(int argc, char** argv) {
  trowel::Options options;
  CLI::App app{"Load test of trowel serve: concurrent clients on a Unix socket"};
  app.add_option("--clients", options.clients, "Concurrent clients (default 32)")
      ->check(CLI::PositiveNumber);
  app.add_option("--duration-s", options.duration_s, "How long the clients call (default 60)")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-calls", options.max_calls, "Calls in all at most (default 100000)")
      ->check(CLI::PositiveNumber);
  app.add_option("--threads", options.threads, "The server's --threads (default: its own)");
  app.add_option("--seed", options.seed, "Seed of the request mix (default 1)");
  CLI11_PARSE(app, argc, argv);
  return trowel::Run(options);
}
