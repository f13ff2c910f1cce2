// Latency of `trowel serve` under concurrent clients, and the server's peak memory.
//
//   build/tests/benchmarks/trowel_server_benchmark [--clients 8] [--route-calls 400]
//       [--plan-calls 48] [--threads N]
//
// Starts the real server on a temporary socket (--threads worker slots, default: one per core),
// then runs, each with `--clients` client threads on their own channels:
//   1. routes: PlanRoute on maps/warehouse_bay.geojson (15 columns) between fixed poses, the
//      site's planner cached by the server after the first call;
//   2. cold routes: the same site under a text the server has not seen, so each call builds the
//      reachable region and the visibility graph;
//   3. plans: PlanCoverage of maps/narrow_strip.geojson (94 m², ~0.1 s of planning).
// and prints p50 / p99 / max latency per call, the calls per second, and VmHWM of the server
// process (its peak resident set). Percentiles need every sample, so this is a plain program
// rather than a Google Benchmark one.
#include <grpcpp/grpcpp.h>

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
  int threads = 0;  // server worker slots; 0: the server's default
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
  return 0;
}

}  // namespace
}  // namespace trowel

int main(int argc, char** argv) { return trowel::Main(argc, argv); }
