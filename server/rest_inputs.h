// The inputs of `trowel resume` and of the Resume RPC, read and checked alike: the interrupted
// plan, the polygons finished by other means, and the executed run's log.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "coverage/site.h"
#include "dynamics/machine.h"
#include "planner/plan.h"
#include "planner/resume.h"

namespace trowel::cli {

// What an interrupted plan file gives the rest: its options and machine, and what the reading
// of the log needs of it.
struct InterruptedRun {
  std::string site_name;               // the plan's `site`
  std::optional<double> pour_area_m2;  // its metrics' (not stated: not known)
  planner::PlanOptions options;
  dynamics::Machine machine;
  planner::InterruptedPlan plan;
  // Where the interrupted plan is itself the rest of an earlier run: what that counted as done
  // (carried on, so a run interrupted twice keeps both parts).
  std::optional<planner::CoveredBefore> earlier;
};

// @throws CommandError naming `source` and the field.
InterruptedRun ReadInterruptedPlan(const std::string& json, const std::string& source);

// A GeoJSON FeatureCollection of Polygon or MultiPolygon features in the site frame (metres):
// areas finished by other means (by hand, by an edger). A polygon may reach past the slab's
// edge (drawn loosely round a finished corner); one wholly off the slab is refused (a file in
// another frame).
// @throws CommandError naming `source` and the feature.
std::vector<coverage::PolygonWithHoles> ReadDonePolygons(const std::string& geojson,
                                                         const std::string& source,
                                                         const coverage::Site& site);

// The resumption from a log: what the run swept (with the earlier part of a run interrupted
// twice), the polygons done, where the machine stands.
// @throws CommandError naming `log_source` and the line.
planner::Resumption ReadResumption(const std::string& csv, const std::string& log_source,
                                   const InterruptedRun& run, const coverage::Site& site,
                                   std::vector<coverage::PolygonWithHoles> done,
                                   planner::LogReading* reading);

}  // namespace trowel::cli
