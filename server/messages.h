// Our value types as the messages of proto/trowel/v1/trowel.proto, and back.
//
// The one bridge between the planner's plain types and protobuf, used by the plan file
// (plan_io.h) and by the service (service.h), so the file `trowel plan` writes is the message
// PlanCoverage returns. A machine message is checked as a profile file is (the values by
// dynamics::ValidateMachine), its faults named as the profile reader names them.
#pragma once

#include <string>
#include <vector>

#include "coverage/plan.h"
#include "dynamics/calibration.h"
#include "dynamics/machine.h"
#include "dynamics/simulator.h"
#include "planner/plan.h"
#include "planner/routes.h"
#include "trowel/v1/trowel.pb.h"

namespace trowel::server {

// JSON the way docs/formats.md wants plan files: proto field names, zeros and falses printed.
// `pretty` adds line breaks and indentation.
std::string ToJson(const google::protobuf::Message& message, bool pretty);
// Parses JSON into `message` (unknown fields ignored when asked); false with protobuf's reason.
bool FromJson(const std::string& json, google::protobuf::Message* message, bool ignore_unknown,
              std::string* error);

v1::Machine MachineToMessage(const dynamics::Machine& machine);
// The profile in a request or a plan: unset → paper-reference; otherwise checked as a profile
// file named `source` would be (cli::CommandError with its message, the key named). An unset
// yaw_inertia_kg_m2 is null. The message cannot tell a missing number from a zero: a reader of
// JSON text checks for missing keys first (plan_io.cc).
dynamics::Machine MachineFromMessage(const v1::Machine& message, bool present,
                                     const std::string& source);

// Request options over the CLI's defaults (planner::PlanOptions). Not yet checked: see
// cli::CheckPlanOptions and cli::CheckLaneSpeed.
planner::PlanOptions PlanOptionsFromMessage(const v1::PlanOptions& message);

// The plan file's message (docs/formats.md, "Plan"); options.lane_speed_mps is the speed in force.
v1::Plan PlanToMessage(const planner::Plan& plan);
// What a plan of the rest of a run takes over from, as its message holds it (values unchecked).
planner::Resumption ResumedFromMessage(const v1::Resumed& message);

v1::Route RouteToMessage(const planner::Route& route);

v1::SimulatedSample SampleToMessage(const dynamics::Sample& sample);

// The calibration report (docs/formats.md, "Calibration report"): the file `trowel calibrate
// --report` writes and the report the Calibrate RPC returns. `options` are those in force.
v1::CalibrationReport ReportToMessage(const dynamics::Machine& start,
                                      const dynamics::CalibrationOptions& options,
                                      const dynamics::CalibrationResult& result);

// What `trowel coverage -o` writes (docs/formats.md, "Coverage output"): the coverage stages of
// `plan`, made for `site` with this machine's footprint and these options.
v1::CoverageOutput CoverageToMessage(const coverage::Site& site, const dynamics::Machine& machine,
                                     const coverage::Footprint& footprint,
                                     const coverage::CoverageOptions& options,
                                     const coverage::CoveragePlan& plan);

}  // namespace trowel::server
