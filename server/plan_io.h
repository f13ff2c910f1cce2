// The plan file (contracts.md, "Plan"), its picture and its path as GeoJSON.
#pragma once

#include <string>

#include "coverage/site.h"
#include "planner/check.h"
#include "planner/plan.h"

namespace trowel::cli {

// The plan as JSON: the Plan message of proto/trowel/v1/trowel.proto (the message PlanCoverage
// returns) with proto field names and zeros printed (contracts.md, "Plan"); numbers round-trip
// exactly.
std::string PlanToJson(const planner::Plan& plan);

// What `trowel check` needs from a plan file. Throws CommandError naming the file and the field.
planner::PlanRecord ParsePlanJson(const std::string& text, const std::string& source);

// Slab, obstacles, edge bands, cells, lanes, turns and transits (one colour per pass), start, end.
std::string PlanSvg(const planner::Plan& plan, const coverage::Site& site);

// The machine-centre path as a GeoJSON FeatureCollection (site frame, metres): one LineString per
// run of samples with the same pass and role, properties {pass, role}.
std::string PlanGeoJson(const planner::Plan& plan);

}  // namespace trowel::cli
