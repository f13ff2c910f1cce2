// Checks a job's schedule without trusting it: what `trowel job` runs before it calls a schedule
// complete, and what the test suite holds every schedule to.
//
// It reads only the job and each machine's plan (commands and samples, as a plan file holds
// them), nothing of the scheduler (no parts, no assignments, no routes):
//  - each machine's plan passes CheckPlan (check.h: replay, sampling, contact with the whole
//    site, labels, figures), coverage aside: a machine finishes only its share;
//  - coverage: for every (zone, pass), the discs' sweep along the samples of every machine in
//    segments of that pass, between the times the pass's window opens and closes for that zone,
//    covers at least `min_coverage_ratio` of the zone's reachable region: the slab of the zone
//    that the discs reach with the zone's seams taken as edges (a disc over a neighbouring zone
//    may be over green concrete), within the site's reachable region (the rows of
//    check_geometry: exact along rows 2 mm apart);
//  - green concrete: no disc of any machine is over a zone (by more than 1 mm) at a sample
//    before the zone's first window opens;
//  - separation: at every sample of every machine, every other machine's enclosing circle
//    (radius L + R2 about its centre, where its samples put it then, linearly between them; at
//    its last pose once its plan has ended; nowhere before its first sample) is at least the
//    job's separation away, less 1 mm.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "planner/check.h"
#include "planner/job.h"

namespace trowel::planner {

struct ZonePassCoverage {
  int zone = 0, pass = 0;
  // The zone's reachable region: what the discs reach of the zone without one over another
  // zone (the zone as a slab of its own, its seams with other zones edges), within the site's
  // reachable region. This is what the pass must cover.
  double reachable_area_m2 = 0.0;
  double covered_area_m2 = 0.0;  // by the pass inside its window
  double coverage_ratio = 0.0;
  // For comparison: the zone's part of the whole site's reachable region, which also holds the
  // strips along seams (the planned clearance each side) and the corners where a seam meets an
  // edge or an obstacle, which only a disc over the neighbouring zone reaches; and the pass's
  // coverage of it.
  double slab_reachable_area_m2 = 0.0;
  double slab_coverage_ratio = 0.0;
};

struct JobCheckReport {
  // Per machine: CheckPlan's verdict with coverage aside, and its first problem.
  std::vector<bool> machine_ok;
  std::vector<std::string> machine_problems;
  // CheckPlan's whole report of each machine's plan (empty for one given no work).
  std::vector<CheckReport> machine_reports;
  std::vector<ZonePassCoverage> coverage;  // zone by zone, pass by pass
  bool coverage_ok = false;
  bool green_ok = false;
  std::string first_green_violation;
  bool separation_ok = false;
  // The least gap between two machines' enclosing circles at any sample; unset where no two
  // machines are on the slab at once.
  std::optional<double> least_separation_m;
  std::string first_separation_violation;
  // One line per failing part, in the order above.
  std::vector<std::string> problems;
  bool ok() const;
};

struct JobCheckOptions {
  double min_coverage_ratio = 0.995;
  double coverage_row_spacing_m = 0.002;
  int coverage_max_rows = 200000;
};

// `plans` are the machines' plans in the job's order (a machine given no work: a record with no
// samples).
JobCheckReport CheckSchedule(const Job& job, const std::vector<PlanRecord>& plans,
                             const JobCheckOptions& options = {});

}  // namespace trowel::planner
