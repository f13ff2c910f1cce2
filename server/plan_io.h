// The plan file (docs/formats.md, "Plan"), its picture and its path as GeoJSON.
#pragma once

#include <string>

#include "coverage/site.h"
#include "planner/check.h"
#include "planner/plan.h"

namespace trowel::cli {

// The plan as JSON: the Plan message of proto/trowel/v1/trowel.proto (the message PlanCoverage
// returns) with proto field names and zeros printed (docs/formats.md, "Plan"); numbers round-trip
// exactly.
std::string PlanToJson(const planner::Plan& plan);

// The most simulator steps `trowel check` replays a plan's segments at: 10^8 steps is 11 days of
// troweling at the default 0.01 s step, far beyond any slab the site limits let in, and a few
// minutes of checking.
inline constexpr double kMaxReplaySteps = 1e8;

// What `trowel check` needs from a plan file. Throws CommandError naming the file and the field.
planner::PlanRecord ParsePlanJson(const std::string& text, const std::string& source);

// Slab, obstacles, edge bands, cells, lanes, turns and transits (one colour per pass), start, end.
std::string PlanSvg(const planner::Plan& plan, const coverage::Site& site);

// The machine-centre path as a GeoJSON FeatureCollection (site frame, metres): one LineString per
// run of samples with the same pass and role, properties {pass, role}.
std::string PlanGeoJson(const planner::Plan& plan);

}  // namespace trowel::cli
