// The planning service of proto/trowel/v1/trowel.proto, served by `trowel serve`.
//
// Each method reads its request with the CLI's own readers and checks (inputs.h, messages.h),
// so bad input gets INVALID_ARGUMENT with the message the CLI prints for the same input (the
// file's path replaced by the request field's name), then runs the same library call the CLI
// makes, so the same request gives the CLI's plan.
//
// Threading: gRPC's synchronous server runs each call on its own thread. The work itself
// (planning, simulating, fitting) runs only in one of `ServiceLimits::worker_slots` slots; a call
// that finds them all taken waits its turn, still honouring its deadline and cancellation, so a
// burst of clients is queued, not refused, and the machine is not oversubscribed.
//
// Deadlines and cancellation: a coverage plan polls, through the planner's progress callback
// (planner/plan.h, PlanProgress: at every stage and before each unit of work inside it, a sweep
// direction, a route query, a lane...), whether its call was cancelled (the client went away,
// the server is shutting down) or its deadline passed, and stops at that poll with CANCELLED or
// DEADLINE_EXCEEDED. What the planner does not poll inside (the reachable region, the route
// graph, the final verification) runs to its end first. A call waiting for a slot gives up as
// soon as it is cancelled. Routes and simulations
// are bounded by the limits below and checked before and after; a calibration (Ceres, no
// callback) runs to its end.
//
// Limits keep one call from taking the server down: requests larger than the server's message
// limit are refused by gRPC itself; sites, simulations and logs larger than the limits here get
// RESOURCE_EXHAUSTED with a message naming the limit.
#pragma once

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "planner/routes.h"
#include "server/inputs.h"
#include "trowel/v1/trowel.grpc.pb.h"

namespace trowel::server {

struct ServiceLimits {
  // Calls that compute at once; the others wait their turn. Must be positive.
  int worker_slots = 2;
  // Pour area (blockouts excluded) of a site to plan on; planning time and the plan's size grow
  // with it (3 456 m² plan in ~6 s, ~100 k trajectory samples).
  double max_site_area_m2 = 10000.0;
  // Vertices of the pour and of polygon obstacles (a round column counts as its 32-gon).
  int max_site_vertices = 10000;
  // RK4 steps of one simulation (Σ duration / step) and the samples it records.
  long long max_simulation_steps = static_cast<long long>(cli::kMaxSimulationSteps);
  long long max_simulation_samples = static_cast<long long>(cli::kMaxSimulationSamples);
  // Rows of all logs of one calibration.
  long long max_calibration_samples = 200'000;
};

// A counting semaphore that hands slots out first come, first served, and whose waiters give up
// when their call does. First come, first served keeps the wait of a burst of calls even: with
// a plain condition variable a late caller may take a freed slot ahead of earlier ones.
class WorkerSlots {
 public:
  explicit WorkerSlots(int slots) : free_(slots) {}
  // Takes a slot; returns false, without one, once `stopped()` is true (polled every 10 ms).
  bool Acquire(const std::function<bool()>& stopped);
  void Release();

 private:
  struct Waiter {
    std::condition_variable wake;
    bool granted = false;
  };
  std::mutex mutex_;
  std::deque<Waiter*> queue_;  // in arrival order
  int free_;
};

// The route planners of the last few sites asked about. Building one (the reachable region,
// then the visibility graph) is most of a route request's time, and a client asking for routes
// usually asks many on one site.
class RoutePlannerCache {
 public:
  explicit RoutePlannerCache(size_t capacity) : capacity_(capacity) {}
  // The planner stored under `key`, or null.
  std::shared_ptr<const planner::RoutePlanner> Find(const std::string& key);
  void Store(const std::string& key, std::shared_ptr<const planner::RoutePlanner> planner);

 private:
  std::mutex mutex_;
  size_t capacity_;
  // Most recently used first.
  std::list<std::pair<std::string, std::shared_ptr<const planner::RoutePlanner>>> entries_;
};

class PlanningService final : public v1::Planning::Service {
 public:
  explicit PlanningService(const ServiceLimits& limits);

  grpc::Status PlanCoverage(grpc::ServerContext* context, const v1::PlanCoverageRequest* request,
                            grpc::ServerWriter<v1::PlanCoverageUpdate>* writer) override;
  grpc::Status Resume(grpc::ServerContext* context, const v1::ResumeRequest* request,
                      grpc::ServerWriter<v1::PlanCoverageUpdate>* writer) override;
  grpc::Status PlanJob(grpc::ServerContext* context, const v1::PlanJobRequest* request,
                       grpc::ServerWriter<v1::PlanJobUpdate>* writer) override;
  grpc::Status PlanRoute(grpc::ServerContext* context, const v1::PlanRouteRequest* request,
                         v1::Route* response) override;
  grpc::Status Simulate(grpc::ServerContext* context, const v1::SimulateRequest* request,
                        v1::SimulateResponse* response) override;
  grpc::Status Calibrate(grpc::ServerContext* context, const v1::CalibrateRequest* request,
                         v1::CalibrateResponse* response) override;

  // From now on every new call gets UNAVAILABLE; calls already in a method carry on. `trowel
  // serve` calls it on SIGTERM/SIGINT, then waits for the calls in flight (calls_in_flight.h).
  void RefuseNewCalls() { refusing_ = true; }

 private:
  std::atomic<bool> refusing_{false};
  ServiceLimits limits_;
  WorkerSlots slots_;
  RoutePlannerCache routes_{8};
};

}  // namespace trowel::server
