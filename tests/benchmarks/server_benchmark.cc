// Latency of `trowel serve` under concurrent clients, and the server's peak memory.
//
//   build/tests/benchmarks/trowel_server_benchmark [--clients 8] [--route-calls 400]
//       [--plan-calls 48] [--threads N] [--cancel-calls 5] [--shutdowns 3]
//
// Starts the real server on a temporary socket (--threads worker slots, default: one per core),
// then runs, each with `--clients` client threads on their own channels:
//   1. routes: PlanRoute on maps/warehouse_bay.geojson (15 columns) between fixed poses, the
//      site's planner cached by the server after the first call;
//   2. cold routes: the same site under a text the server has not seen, so each call builds the
//      reachable region and the visibility graph;
//   3. plans: PlanCoverage of maps/narrow_strip.geojson (94 m², ~0.1 s of planning).
// and prints p50 / p99 / max latency per call, the calls per second, and VmHWM of the server
// process (its peak resident set). Then, one client at a time:
//   4. cancel latency: on a server with one worker slot, a plan of maps/warehouse_bay.geojson
//      cancelled at the first progress update of a stage; the figure is the time from the cancel
//      to the answer of a route asked right after it (which waits for the slot the planner
//      holds until its next poll), less the route's latency on an idle server;
//   5. shutdown: SIGINT to a server (--grace-s 0.2) with a bay plan in its passes, to the
//      server's exit.
// These are the wall-clock figures the tests do not assert (tests/planner/cancellation_test.cc
// counts the planner's polls instead). Percentiles need every sample, so this is a plain program
// rather than a Google Benchmark one.
#include <grpcpp/grpcpp.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tests/server/client.h"
#include "tests/server/serve_process.h"
#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel {
namespace {

struct Options {
  int clients = 8;
  int route_calls = 400;  // in all, shared among the clients
  int plan_calls = 48;
  int threads = 0;       // server worker slots; 0: the server's default
  int cancel_calls = 5;  // per stage
  int shutdowns = 3;
};

// Peak resident set of a process, from /proc/<pid>/status (VmHWM), in MiB.
double PeakRssMiB(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  return -1.0;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

// Runs `calls` calls of `one` over `clients` threads; prints the latency figures.
template <typename Call>
void Measure(const char* name, const std::string& socket, int clients, int calls, Call one) {
  std::vector<double> latencies;
  std::mutex mutex;
  std::atomic<int> next{0}, failures{0};
  const double start = testing::Now();
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c)
    threads.emplace_back([&] {
      const auto stub = v1::Planning::NewStub(testing::Connect(socket));
      std::vector<double> mine;
      for (int i = next++; i < calls; i = next++) {
        const double t = testing::Now();
        if (!one(*stub, i)) ++failures;
        mine.push_back(testing::Now() - t);
      }
      std::lock_guard<std::mutex> lock(mutex);
      latencies.insert(latencies.end(), mine.begin(), mine.end());
    });
  for (std::thread& t : threads) t.join();
  const double wall = testing::Now() - start;
  std::printf(
      "%-34s %5d calls %2d clients  p50 %8.1f ms  p99 %8.1f ms  max %8.1f ms  %7.1f calls/s"
      "  failures %d\n",
      name, calls, clients, 1e3 * Percentile(latencies, 0.5), 1e3 * Percentile(latencies, 0.99),
      1e3 * Percentile(latencies, 1.0), calls / wall, failures.load());
}

// A route across maps/rectangle.geojson: its latency, or -1 if it failed.
double RouteSeconds(v1::Planning::Stub& stub) {
  v1::PlanRouteRequest request;
  request.set_site_geojson(testing::ReadFile(testing::SourcePath("maps/rectangle.geojson")));
  request.mutable_start()->set_x_m(2);
  request.mutable_start()->set_y_m(2);
  request.mutable_goal()->set_x_m(25);
  request.mutable_goal()->set_y_m(15);
  const double start = testing::Now();
  grpc::ClientContext context;
  v1::Route route;
  const bool ok = stub.PlanRoute(&context, request, &route).ok() && route.found();
  return ok ? testing::Now() - start : -1.0;
}

// 4. above, for each stage.
void MeasureCancel(const testing::TempDir& dir, int calls) {
  testing::ServeProcess server(dir.File("one.sock"), {"--threads", "1"});
  if (!server.WaitServing()) {
    std::fprintf(stderr, "one-slot server did not start: %s\n", server.Stderr().c_str());
    return;
  }
  const auto stub = v1::Planning::NewStub(testing::Connect(server.socket()));
  double idle_s = 1e9;
  for (int i = 0; i < 5; ++i) idle_s = std::min(idle_s, RouteSeconds(*stub));
  const v1::PlanCoverageRequest bay = testing::CoverageRequest("maps/warehouse_bay.geojson");
  for (const char* stage : {"coverage", "routes", "pass 1", "pass 2"}) {
    std::vector<double> stopped;
    int failures = 0;
    for (int i = 0; i < calls; ++i) {
      double cancelled_at = 0.0;
      const testing::PlanCall call = testing::PlanCoverage(
          *stub, bay, 300.0, [&](const v1::PlanProgress& p, grpc::ClientContext& context) {
            if (cancelled_at == 0.0 && p.stage().rfind(stage, 0) == 0) {
              cancelled_at = testing::Now();
              context.TryCancel();
            }
          });
      const double route_s = RouteSeconds(*stub);
      if (call.status.error_code() != grpc::StatusCode::CANCELLED || route_s < 0) {
        ++failures;
        continue;
      }
      stopped.push_back(testing::Now() - cancelled_at - idle_s);
    }
    std::printf(
        "cancel at \"%s\" (bay, 1 slot) %5d calls  p50 %8.1f ms  max %8.1f ms  (idle route "
        "%.1f ms)  failures %d\n",
        stage, calls, 1e3 * Percentile(stopped, 0.5), 1e3 * Percentile(stopped, 1.0), 1e3 * idle_s,
        failures);
  }
}

// 5. above.
void MeasureShutdown(const testing::TempDir& dir, int runs) {
  std::vector<double> exits;
  int failures = 0;
  const v1::PlanCoverageRequest bay = testing::CoverageRequest("maps/warehouse_bay.geojson");
  for (int i = 0; i < runs; ++i) {
    testing::ServeProcess server(dir.File("stop.sock"), {"--grace-s", "0.2"});
    if (!server.WaitServing()) {
      ++failures;
      continue;
    }
    const auto stub = v1::Planning::NewStub(testing::Connect(server.socket()));
    double signalled_at = 0.0;
    testing::PlanCoverage(*stub, bay, 300.0, [&](const v1::PlanProgress& p, grpc::ClientContext&) {
      if (signalled_at == 0.0 && p.stage().rfind("pass", 0) == 0) {
        signalled_at = testing::Now();
        server.Signal(SIGINT);
      }
    });
    if (signalled_at == 0.0 || server.WaitExit(60.0) != 0) {
      ++failures;
      continue;
    }
    exits.push_back(testing::Now() - signalled_at);
  }
  std::printf(
      "SIGINT, bay plan in flight, grace 0.2 s %3d runs  p50 %8.1f ms  max %8.1f ms to exit"
      "  failures %d\n",
      runs, 1e3 * Percentile(exits, 0.5), 1e3 * Percentile(exits, 1.0), failures);
}

int Main(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    const int value = std::atoi(argv[i + 1]);
    if (flag == "--clients")
      o.clients = value;
    else if (flag == "--route-calls")
      o.route_calls = value;
    else if (flag == "--plan-calls")
      o.plan_calls = value;
    else if (flag == "--threads")
      o.threads = value;
    else if (flag == "--cancel-calls")
      o.cancel_calls = value;
    else if (flag == "--shutdowns")
      o.shutdowns = value;
    else {
      std::fprintf(stderr, "unknown flag %s\n", argv[i]);
      return 2;
    }
  }
  testing::TempDir dir;
  std::vector<std::string> extra;
  if (o.threads > 0) extra = {"--threads", std::to_string(o.threads)};
  testing::ServeProcess server(dir.File("bench.sock"), extra);
  if (!server.WaitServing()) {
    std::fprintf(stderr, "server did not start: %s\n", server.Stderr().c_str());
    return 1;
  }
  std::printf("%s", server.Stdout().c_str());
  std::printf("server peak RSS after start: %.1f MiB\n", PeakRssMiB(server.pid()));

  const std::string warehouse =
      testing::ReadFile(testing::SourcePath("maps/warehouse_bay.geojson"));
  // Entry to exit across the bay, and to points between the columns.
  const double goals[][3] = {{70, 46, 3.14159}, {40, 3, 0},  {6, 42, 1.57}, {66, 6, 0},
                             {30, 30, 0},       {54, 18, 3}, {18, 18, 1},   {42, 42, 2}};
  auto route = [&](v1::Planning::Stub& stub, int i) {
    v1::PlanRouteRequest request;
    request.set_site_geojson(warehouse);
    request.mutable_start()->set_x_m(2);
    request.mutable_start()->set_y_m(2);
    const double* g = goals[i % 8];
    request.mutable_goal()->set_x_m(g[0]);
    request.mutable_goal()->set_y_m(g[1]);
    request.mutable_goal()->set_heading_rad(g[2]);
    request.set_goal_heading_matters(true);
    grpc::ClientContext context;
    v1::Route response;
    return stub.PlanRoute(&context, request, &response).ok() && response.found();
  };
  // A site text the server has not seen (trailing spaces differ): the reachable region and the
  // visibility graph are built for the call, as for a client's first route on a site.
  auto cold_route = [&](v1::Planning::Stub& stub, int i) {
    v1::PlanRouteRequest request;
    request.set_site_geojson(warehouse + std::string(1000 + i, ' '));
    request.mutable_start()->set_x_m(2);
    request.mutable_start()->set_y_m(2);
    request.mutable_goal()->set_x_m(70);
    request.mutable_goal()->set_y_m(46);
    grpc::ClientContext context;
    v1::Route response;
    return stub.PlanRoute(&context, request, &response).ok() && response.found();
  };
  const v1::PlanCoverageRequest strip = testing::CoverageRequest("maps/narrow_strip.geojson");
  auto plan = [&](v1::Planning::Stub& stub, int) {
    const testing::PlanCall call = testing::PlanCoverage(stub, strip, 120.0);
    return call.status.ok() && call.plan.has_value();
  };

  Measure("warm-up (routes, 1 client)", server.socket(), 1, 16, route);
  Measure("PlanRoute warehouse_bay, 1 client", server.socket(), 1, o.route_calls / 4, route);
  Measure("PlanRoute warehouse_bay", server.socket(), o.clients, o.route_calls, route);
  Measure("PlanRoute warehouse_bay cold", server.socket(), o.clients, o.plan_calls, cold_route);
  Measure("PlanCoverage narrow_strip, 1 client", server.socket(), 1, o.plan_calls / 4, plan);
  Measure("PlanCoverage narrow_strip", server.socket(), o.clients, o.plan_calls, plan);
  std::printf("server peak RSS (VmHWM): %.1f MiB\n", PeakRssMiB(server.pid()));
  MeasureCancel(dir, o.cancel_calls);
  MeasureShutdown(dir, o.shutdowns);
  return 0;
}

}  // namespace
}  // namespace trowel

int main(int argc, char** argv) { return trowel::Main(argc, argv); }
