// One pass of one piece of the slab, planned as candidates: each layout is driven from the
// pass's start, judged on its simulated samples and the planner's coverage raster, and the best
// by one rule (Better) is kept. Internal to trowel_planner.
//
//   standard      the slab's own strips in the order OrderCells finds, a turn in place between
//                 lanes, then the mop-up (turning in place only);
//   with spins    the same strips with a full turn at each patch the standard layout left
//                 ordered in among them, then the mop-up (turning in place, where patches were
//                 left);
//   headland      edging runs round the piece and its holes, then the lanes coverage lays inside
//                 them joined by U-turns at speed, then the mop-up and, without turns in place,
//                 stabs (where coverage gives the piece a headland layout);
//   flow          the headland layout with lanes straight through the small holes (columns,
//                 drains), each swerved round at speed (flow.cc), and edging runs round the
//                 others only (turning in place, where the piece has a small hole);
//   shuttle       a corridor too narrow to turn in driven forward and back along its two sides
//                 (without turns in place, where no other layout drives a lane);
//   continued     resuming an interrupted run, in the pass it was on: the interrupted plan taken
//                 up again at its next stop or straight run and played on, then the mop-up
//                 (rest.cc).
//
// Resuming a run (PlanRest), every layout sees only what is left of the pass: its raster starts
// with the logged sweep, its lanes are cut to what is left beside them, and edging runs that
// finish nothing are not driven (PassScope, PassLeft).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "planner/internal/plan_context.h"

namespace trowel::planner::internal {

// What a way of driving a pass did, for the plan once it is kept.
struct Drive {
  std::vector<PlanIssue> issues;
  int lanes = 0, turns = 0;
};

// One way of driving the pass, from its start: the executor after it (every segment and
// sample of the plan so far), what it did, and the pass's coverage by the planner's raster.
struct PassCandidate {
  Executor end;
  Drive drive;
  double ratio = 0.0;
};

// Whether a candidate beats another: one that finishes the pass (kMopUpTargetRatio) beats one
// that does not; of two that do, the one that ends sooner; of two that do not, the one that
// covers more.
bool Better(const PassCandidate& a, const PassCandidate& b);

// The strips of a pass's lanes (cells' lanes in coverage's order), each with its four ways;
// strips the machine cannot reach become issues.
struct Strips {
  std::vector<int> cell_ids;
  std::vector<std::vector<CellWay>> ways;
  std::vector<CellWays> tour_ways;
  std::vector<PlanIssue> issues;
};

// A stop of a pass's tour: a strip run one of its ways, or a full turn in place at a patch.
struct Stop {
  int strip = -1;  // index into Strips, or −1 for a spin
  int way = 0;
  coverage::Point2 spin_at;
};

// Where the pass stands: which piece, which pass, and what is known before it is driven.
struct PassScope {
  size_t piece_index = 0;
  int k = 0;
  const coverage::PolygonWithHoles& piece;             // the piece's admissible centres
  const std::optional<coverage::CoveragePlan>& inner;  // its headland coverage, if any
  const coverage::TrajectoryCoverage& blank;           // an empty raster of its reachable region
  const std::optional<coverage::CoveragePlan>& flow;   // its flow coverage, if any
  const std::vector<coverage::Ring>& swerve_round;     // the holes the flow layout swerves round
  const coverage::PassPlan& lanes;                     // the slab's own lanes of the pass
  // Resuming a run: the patches of the pass left to do as it starts (PassLeft), which edging
  // runs must come near to be driven; none otherwise.
  const std::vector<coverage::PolygonWithHoles>* left_before = nullptr;
  // Resuming a run in this pass: the interrupted plan from the interruption on, to continue it
  // (PassPlanner::Continued); none otherwise.
  const Resumption* continuing = nullptr;
};

// What is left of a pass on a piece where a plan resumes an interrupted run (PlanRest).
struct PassLeft {
  // The piece's reachable region less what was finished by other means, with the logged sweep
  // of the pass already laid on it: the pass's raster from its start.
  coverage::TrajectoryCoverage raster;
  // Its patches left, at least kMopUpNoise_m2 each.
  std::vector<coverage::PolygonWithHoles> patches;
  // Nothing worth a trip is left (the raster's ratio at least `enough`, kMopUpTargetRatio or
  // less).
  bool finished = false;
};
PassLeft LeftOf(const SiteSetting& s, const CoveredBefore& before,
                const coverage::Region& piece_reachable, int k, double enough);

// The parts of a pass's lanes that something left lies beside: a stretch of a lane is kept where
// a patch reaches within half the lane spacing of its line (the band of the slab that lane, of
// all the pass's lanes, lies nearest), run on kRunOn_m either way, stretches less than kBridge_m
// apart joined; lanes with nothing kept are dropped. Each kept stretch is a lane of the same
// cell, so a lane cut in two is run like one a column splits.
coverage::PassPlan LanesLeft(const coverage::PassPlan& lanes,
                             const std::vector<coverage::PolygonWithHoles>& patches,
                             double lane_spacing_m);

// What planning a pass gives the plan, besides the executor it leaves at the pass's end.
struct PassOutcome {
  std::vector<PlanIssue> issues;  // in the order the plan lists them
  int not_planned_issue = -1;     // index in `issues` of the "has no lanes" issue, if any
  std::string short_why;          // why the pass may fall short, where the planner knows
  int lanes = 0, turns = 0;
};

// The order in which the flow layout's mop-up visits its patches: a short open tour from `from`
// (nearest neighbour, then 2-opt on straight distances) rather than nearest first, since its
// patches lie beside every small hole and nearest-first leaves far ones to long trips at the end
// (flow.cc). Every target once.
std::vector<coverage::Point2> MopUpTour(std::vector<coverage::Point2> targets,
                                        coverage::Point2 from);

class PassPlanner {
 public:
  // `ex` is the plan's executor, at the pass's start; Plan leaves it at the kept candidate's end.
  PassPlanner(const SiteSetting& setting, const PassScope& scope, Executor& ex);

  PassOutcome Plan();

 private:
  // The layouts, each from the pass's start (StartOver); none where it does not apply.
  PassCandidate Standard(const Strips& strips, std::vector<coverage::Point2>* patches);
  PassCandidate WithSpins(const Strips& strips, const std::vector<coverage::Point2>& patches);
  // The headland layout on `inner`'s lanes; with `flow`, the flow layout: the lanes swerve round
  // the small holes (flow.cc) and only the other holes get edging runs. Says why not in
  // *why_not, if given, where the edging run finds no turn.
  std::optional<PassCandidate> Headland(const coverage::CoveragePlan& inner, bool flow,
                                        std::string* why_not);
  std::optional<PassCandidate> Shuttled();
  // Resuming a run: to the interrupted plan's next stop at rest in this pass, its segments
  // played from there to the pass's end, then the mop-up (rest.cc). None where the plan has no
  // such stop or a move finds no room.
  std::optional<PassCandidate> Continued();

  // The pass's strips, from where the machine stands at the pass's start.
  Strips StripsOf(const coverage::PassPlan& lanes_of, const coverage::Region& link_region);
  // Lanes of two cells join a strip if the turn between them, at either end, is no worse than
  // twice the straight stop-turn-go move: round a column, not round a wall.
  bool Joins(const coverage::Lane& a, const coverage::Lane& b);

  // Drives the stops in order; a stop with no room for a move it needs is left out, and said.
  // With `uturns`, consecutive lanes are joined by a U-turn at speed wherever it stays on
  // admissible centres (Executor::UTurn), by a turn in place elsewhere.
  Drive DriveTour(const std::vector<Stop>& stops, const Strips& strips, bool uturns);
  Moved DriveStop(const std::vector<Stop>& stops, size_t i, const Strips& strips, bool uturns,
                  Drive& d);
  std::vector<Stop> StopsOf(const Tour& tour, const std::vector<coverage::Point2>& spins) const;
  Tour Order(const std::vector<CellWays>& ways, const coverage::Pose2& from);

  // The mop-up: a full turn in place at the admissible centre nearest each patch still left,
  // nearest first, at most two rounds. `known`, if given, are the patches as the pass stands
  // (with its ratio), already measured. Returns the pass's coverage ratio.
  double MopUp(const std::vector<coverage::Point2>* known = nullptr, double known_ratio = 0.0);
  // The flow layout's mop-up (flow.cc): straight runs along each long, narrow patch first (the
  // band a row of columns leaves along it where they stand closer together than a swerve out
  // and back), then MopUp. Returns the pass's coverage ratio.
  double FlowMopUp();
  // Without turns in place: stabs into what the mop-up leaves (stabs.cc).
  double StabUp(double known_ratio);

  // The headland layout's edging runs (headland.cc).
  std::vector<coverage::Point2> Inset(const coverage::Ring& outline) const;
  // Whether an edging run along `ring` finishes anything: always, but where a resumed pass
  // starts with patches left (PassScope::left_before), only if one comes within the reach of the
  // ring (rest.cc).
  bool RunNeeded(const std::vector<coverage::Point2>& ring) const;
  Moved EdgingRun(const std::vector<coverage::Point2>& r, size_t from);
  size_t RingStart(std::vector<coverage::Point2>* ring) const;
  void HoleRuns(const Strips& inner_strips);

  // into_the_ends: each line driven on into the corridor's ends as far as the machine, facing
  // along it, keeps the clearance (SiteSetting::fits), and the lines side_inset_m inside the
  // admissible centres' long sides; otherwise the Corridor's lines and ends.
  bool Shuttle(bool into_the_ends, double side_inset_m);

  // A run of distance_m along `lane` from where the machine is (on the lane's line, or settling
  // onto it out of a U-turn), cruising at the lane speed and arriving moving (Cruise) or, with
  // `stop`, at rest (CruiseToStop); in the flow layout it swerves round each small hole on its
  // way (flow.cc).
  Moved LaneRun(const coverage::Lane& lane, double distance_m, bool stop);
  // Where a U-turn onto `next` should land, across it (left positive): aside by the offset that
  // clears the first small hole on it where that hole lies too near its start to swerve round,
  // else on it (0).
  double EntryAside(const coverage::Lane& next) const;

  // Back to the pass's start, its coverage raster empty again.
  void StartOver();
  PassCandidate Candidate(Drive&& drive, double ratio) const {
    return {ex_, std::move(drive), ratio};
  }
  // Patches of the reachable region the pass so far leaves unfinished, as the admissible
  // centres nearest to them (where a full turn in place finishes them); the raster is extended
  // with the samples laid since the last look. Sets *ratio to the pass's coverage so far.
  std::vector<coverage::Point2> PatchesLeft(
      double* ratio, std::vector<coverage::PolygonWithHoles>* polygons = nullptr);

  const SiteSetting& s_;
  const PassScope& scope_;
  const int k_;
  Executor& ex_;
  const Executor before_pass_;
  const coverage::Pose2 here_;
  std::optional<coverage::Pose2> finish_;
  const size_t pass_first_sample_;
  // The flow layout is being driven: lanes swerve round scope_.swerve_round, those holes get no
  // edging run, and the mop-up follows MopUpTour.
  bool flow_ = false;
  double aside_m_ = 0.0;  // the line the last U-turn aimed at, across its lane (EntryAside)
  // Past this plan time the candidate being driven cannot win, and is given up (Plan).
  double losing_after_s_ = kInf;
  coverage::TrajectoryCoverage pass_coverage_;
  size_t fed_;
};

}  // namespace trowel::planner::internal
