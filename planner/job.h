// A finishing job: zones placed at different times, each pass inside its window, several machines.
//
// Concrete is finished against the clock. A zone carries a machine only once it has set enough
// (the first pass's window opens), each pass has a window after the zone was placed, and a large
// pour is placed zone by zone and finished by several machines at once. ScheduleJob turns a job
// (docs/formats.md, "Job") into one plan per machine on the job's clock:
//
//   parts    each zone's piece of the pour planned by PlanSite pass by pass, each pass from rest
//            where the machine is set down on it (pass 0 in its best direction, later ones at
//            90° or along it); and, for M machines, cut into M strips of equal area along each
//            pass's lanes, each strip planned for its pass: the (zone, pass, part) items, each a
//            run of a plan's commands from rest to rest;
//   schedule items are handed out one at a time (list scheduling): of the items whose previous
//            pass is done on the whole zone, those that could start before the earliest of them
//            could end compete, the one whose window closes first wins, and it goes to the
//            machine that would finish it first (of those finishing together, the nearest);
//   assembly each machine is set down at its entry, waits (segments of role wait, no tilt) where
//            its next item is not open yet, drives to the item's start on a transit route over
//            the zones open at that time only, and plays the item's commands;
//   separate every item laid is simulated and held against the other machines' trajectories; a
//            machine in the way that has finished its work drives aside, else the start is put
//            off, else the item goes to the next machine;
//   choose   cutting every zone into 1 and into M parts are both scheduled and judged by the job
//            check, and the schedule with the fewer issues, then the shorter makespan, is kept.
//
// The schedule is then judged by CheckSchedule (job_check.h), which shares none of this, and is
// complete only where it passes. docs/jobs.md has the measured cases.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "coverage/site.h"
#include "dynamics/machine.h"
#include "planner/plan.h"

namespace trowel::planner {

struct JobZone {
  std::string name;
  coverage::PolygonWithHoles polygon;  // site frame; outer CCW, holes CW
  double placed_at_s = 0.0;            // on the job's clock
};

// A pass's window, in seconds after a zone was placed.
struct JobPass {
  std::string name;
  double earliest_s = 0.0;
  double latest_s = 0.0;
};

struct JobMachine {
  std::string name;
  dynamics::Machine machine;
  coverage::Pose2 entry;  // where it is set down
  double available_from_s = 0.0;
};

struct Job {
  std::string name;
  coverage::Site site;
  std::vector<JobZone> zones;
  std::vector<JobPass> passes;
  std::vector<JobMachine> machines;
  // Least distance between the enclosing circles (radius L + R2) of any two machines.
  double separation_m = 1.0;
  // Overlap, cross passes, turns in place, clearance; `passes` is the job's pass count.
  PlanOptions options;
};

// Zones partition the pour when no two overlap by more than this and their union is the pour to
// within kZoneCoverTolerance of its area (docs/formats.md, "Job").
inline constexpr double kZoneOverlapTolerance_m2 = 1e-4;
inline constexpr double kZoneCoverTolerance = 1e-3;

// The checks of a job beyond those of its site (ValidateSite) and its profiles (ValidateMachine):
// names, windows (earliest < latest, finite, passes in order), zones (simple rings, partitioning
// the pour), machines (distinct names, entries on the admissible centres of the slab, one disc
// geometry for all), separation, options. On failure writes one line naming the item to *error:
// `zone 2 ("Z3"): overlaps zone 1 ("Z2") by 3.2 m2`.
bool ValidateJob(const Job& job, std::string* error);

// Work of one pass on one part of a zone, as scheduled.
struct JobAssignment {
  int zone = 0;
  int pass = 0;
  int part = 0;  // of the zone's parts, 0-based
  int part_count = 1;
  int machine = 0;
  double start_s = 0.0, end_s = 0.0;  // of the item's own commands (not the drive there)
  double window_start_s = 0.0, window_end_s = 0.0;
  // What the part plan's own verification says the pass covers of the part's reachable slab.
  double planned_coverage_ratio = 0.0;
  // What the job check measured the pass to cover of the whole zone's reachable slab inside its
  // window (every part and machine together): CheckSchedule's figure.
  double checked_coverage_ratio = 0.0;
  // The same of the zone's part of the whole slab's reachable region, seams included
  // (ZonePassCoverage::slab_coverage_ratio).
  double checked_slab_coverage_ratio = 0.0;
};

// A (zone, pass) that misses its window, or could not be planned.
struct JobIssue {
  int zone = 0;
  int pass = 0;
  std::string message;
  double shortfall_s = 0.0;  // how late it ends (0: not late but not done)
};

struct MachineSchedule {
  std::string name;
  Plan plan;  // on the job's clock: starts when the machine is set down
  double idle_s = 0.0;
};

struct JobMetrics {
  double makespan_s = 0.0;  // when the last machine finishes, on the job's clock
  // The least gap between two machines' enclosing circles, as the job check measures it at
  // every sample; unset where fewer than two machines are on the slab at once.
  std::optional<double> least_separation_m;
  // Least (window end − end) over the assignments; negative where one is late.
  double least_window_slack_s = 0.0;
  double planning_time_s = 0.0;
  int parts_per_zone = 1;  // the cut kept
};

enum class ScheduleStatus { kComplete, kIncomplete };

struct Schedule {
  std::string job_name;
  ScheduleStatus status = ScheduleStatus::kIncomplete;
  std::string status_message;
  std::vector<MachineSchedule> machines;
  std::vector<JobAssignment> assignments;
  JobMetrics metrics;
  std::vector<JobIssue> issues;
  // Where windows are missed: the fewest machines (the first one repeated, at its entry and from
  // its time) found to meet them all, by scheduling again with more; 0 where none up to
  // kMaxMachinesTried did, where no window is missed, or the schedule is complete.
  int machines_needed = 0;
  // Whether a (zone, pass) is late, not driven, or short of its coverage inside its window: what
  // more machines might mend (other issues, the machines too close, more would not).
  bool windows_missed = false;
};

inline constexpr int kMaxMachinesTried = 8;

// Progress: fraction in [0, 1] and the stage; return false to cancel (throws PlanCancelled).
using JobProgress = std::function<bool(double fraction, const std::string& stage)>;

// Schedules a validated job (ValidateJob). Windows missed are issues, not errors.
// @throws std::invalid_argument for a job ValidateJob refuses; PlanCancelled when progress says.
Schedule ScheduleJob(const Job& job, const JobProgress& progress = {});

// The zone's piece(s) of the pour (zone ∩ pour, exact booleans).
coverage::Region ZoneOnPour(const Job& job, int zone);

}  // namespace trowel::planner
