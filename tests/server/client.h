// Client side of the server tests and benchmark: calls on the real service through the generated
// C++ stubs, and comparisons of what it returns with what the CLI writes.
#pragma once

#include <grpcpp/grpcpp.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "trowel/v1/trowel.grpc.pb.h"

namespace trowel::testing {

// The outcome of one PlanCoverage call: its status, the progress updates and the plan (the last
// update), and how many updates came after the plan (should be none).
struct PlanCall {
  grpc::Status status;
  std::vector<v1::PlanProgress> progress;
  std::optional<v1::Plan> plan;
  int updates_after_plan = 0;
};

// Calls PlanCoverage with a deadline timeout_s from now (0: none). `on_progress` sees each
// progress update with the call's context, e.g. to cancel it.
PlanCall PlanCoverage(
    v1::Planning::Stub& stub, const v1::PlanCoverageRequest& request, double timeout_s = 0.0,
    const std::function<void(const v1::PlanProgress&, grpc::ClientContext&)>& on_progress = {});

// A request for a site file of the source tree (path relative to it).
v1::PlanCoverageRequest CoverageRequest(const std::string& site);

// A file parsed strictly (no unknown fields) into a message: the CLI's plan file as v1::Plan,
// a profile file as v1::Machine. Fails the test on a parse error.
template <typename Message>
Message MessageFromJsonFile(const std::string& path);

// The plans are equal field by field, planning_time_s aside. Returns the differences.
std::string PlanDifferences(v1::Plan a, v1::Plan b);

// Seconds on a monotonic clock.
double Now();

}  // namespace trowel::testing
