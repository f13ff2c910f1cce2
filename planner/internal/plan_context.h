// What the steps of PlanSite (plan.cc) share: the site's setting, read-only once set up; the
// progress reporter; driving a route on the executor; and the small geometric questions every
// layout asks of the admissible centres. Internal to trowel_planner.
//
// The steps, in order (docs/design.md, "The code of plan assembly"):
//   plan.cc           validation, coverage, the slab's pieces and where the machine is set down,
//                     the route planner, then piece by piece and pass by pass a PassPlanner, the
//                     way to the exit, the trajectory's verification and the plan's status;
//   pass_planner.cc   one pass: its layouts (standard, standard with spins, headland, shuttle)
//                     each driven from the pass's start as a candidate, the best kept (Better);
//   headland.cc       the headland layout's edging runs;
//   stabs.cc          the mop-up without turns in place.
#pragma once

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "coverage/footprint.h"
#include "coverage/geometry.h"
#include "coverage/lanes.h"
#include "coverage/plan.h"
#include "coverage/site.h"
#include "dynamics/machine.h"
#include "planner/ordering.h"
#include "planner/plan.h"
#include "planner/primitives.h"
#include "planner/routes.h"

namespace trowel::planner::internal {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// How far a sample may stray outside the admissible centres (which keep the planned clearance)
// before the move that laid it is not kept: rounding, and lane ends laid on the boundary itself.
inline constexpr double kStrayTolerance_m = 5e-4;

// How far inside the admissible centres' boundary an edging run (and a corridor's shuttle line)
// is driven. The admissible centres keep the planned clearance already (PlanOptions::clearance_m),
// so turning in place this only keeps the run's corners off the boundary itself, where the
// ring's own vertex put a disc on the edge to rounding; what it leaves between the run's swath
// and the reachable region's edge is a strip this wide, so it is kept small. A three-point turn
// swings a little to the side and needs more: at 3 mm every corner turn of the rectangle's run
// found no room.
inline constexpr double kEdgeInset_m = 0.003;
inline constexpr double kEdgeInsetThreePoint_m = 0.005;
// A shuttle's lines (PassPlanner::Shuttle) turn only in its sidesteps, whose slip dies out along
// the straight line after them: they can run nearer the sides (at 5 mm they left 0.34 m2 of the
// narrow strip's 93 m2 unfinished along them).
inline constexpr double kShuttleSideInset_m = 0.001;
// How far short of where the machine no longer fits a shuttle's line stops in a corridor's end:
// room for the stop's overshoot, and for a rest that plays the line from a take-up a centimetre
// off the plan (planner/internal/rest.cc).
inline constexpr double kShuttleEndRoom_m = 0.02;
// How far past the last patch left on its side a shuttle's line is driven (the planner's raster
// is 5 cm; a disc finishes a point beside its centre's path only as the centre passes it).
inline constexpr double kShuttlePad_m = 0.1;
// A machine standing less than this inside a shuttle's line drives on beside it rather than
// sidestepping onto it (a sidestep takes some 5 s and 1.4 m of corridor).
inline constexpr double kShuttleAside_m = 0.02;
// How far askew of a corridor a machine may stand for a shuttle to square it up first (a rest:
// turned by a push, 20° in the resume test, with the log's noise on it).
inline constexpr double kShuttleSquareUp_rad = 0.6;

// How many corners (or stabs) a run that is stuck goes back to find one where it can turn.
inline constexpr size_t kStuckBacktrack = 6;

// Uncovered patches worth a trip: any above kMopUpPatch_m2, which a finisher would see; while the
// pass is short of kMopUpTargetRatio, also the small ones down to kMopUpNoise_m2 (below that a
// patch is raster noise along an edge).
inline constexpr double kMopUpPatch_m2 = 0.25;
inline constexpr double kMopUpNoise_m2 = 0.02;
inline constexpr double kMopUpTargetRatio = 0.997;

// Patches narrower than this on average (about a raster cell: what tracking noise frays along
// the edge of a logged sweep) are not driven for (LeftOf, PassPlanner::Shuttle).
inline constexpr double kThinPatch_m = 0.06;
// A patch's mean width: its area over half its perimeter (holes' included).
double MeanWidth_m(const coverage::PolygonWithHoles& patch);

// Progress of a plan (plan.h, PlanProgress): each stage's start, and polls from the loops inside
// them. Every poll asks the caller's callback, with no clock in between: the polls of a plan
// depend on its inputs alone, so a cancellation (a deadline, a client gone) stops the planner
// after an amount of work that tests can count rather than time.
class Progress {
 public:
  explicit Progress(const PlanProgress& callback) : callback_(callback) {}
  // @throws PlanCancelled if the callback says so.
  void Report(double fraction, const std::string& stage);
  void Poll() { Report(last_fraction_, last_stage_); }

 private:
  const PlanProgress& callback_;
  double last_fraction_ = 0.0;
  std::string last_stage_;
};

// What every step of planning a site reads, set up once by PlanSite.
struct SiteSetting {
  const coverage::Site& site;
  const PlanOptions& options;
  const dynamics::Machine& machine;
  coverage::Footprint footprint;
  const coverage::CoveragePlan& coverage;  // the slab's own cells and lanes, pass by pass
  const coverage::Region& admissible;      // where the machine's centre may be
  double v_max = 0.0;                      // m/s
  double lane_speed = 0.0;                 // m/s, in force on lanes
  double lane_spacing = 0.0;               // m
  double yaw_max = 0.0;                    // rad/s
  double surge_tau_s = 0.0, yaw_tau_s = 0.0;
  RouteOptions route_options;
  const RoutePlanner& router;
  RouteTimes& times;  // route-time queries, cached
  Progress& progress;
  int pass_count = 0;
  size_t piece_count = 0;
  // Whether a state's centre is on the admissible centres (the test of turns and U-turns).
  std::function<bool(const dynamics::State&)> inside;
  // What every recorded sample is confined to (Executor::Confine): the admissible centres, to
  // kStrayTolerance_m.
  std::function<bool(const dynamics::State&)> confined;
  // Wider: whether a state keeps the planned clearance at its heading (FitsAtHeading), what a
  // shuttle's lines are confined to where they run on into a corridor's ends. Only there: a move
  // that ended at rest off the admissible centres elsewhere would leave the next route nowhere to
  // start from.
  std::function<bool(const dynamics::State&)> fits;

  // Progress through the piece's pass k, `done` of the way.
  double PassProgress(size_t piece_index, int k, double done) const;
  std::string PassStage(int k) const;  // "pass 2 of 3"
};

// The holes of the admissible centres the flow layout's lanes swerve round (Executor::Swerve)
// rather than stop at: those no wider than kMaxSwerveHole_m between any two of their corners.
// A lane through the middle of such a hole moves aside by at most about half that, 2 m, which
// two arcs of the swerve radius do in about 5 m of lane; a column up to 1 m square grown by the
// reference machine's reach (0.9 m) and the clearance is such a hole (its diagonal 4.0 m), and
// so are drains, pits and small blockouts. Bigger holes split the cells.
inline constexpr double kMaxSwerveHole_m = 4.0;
bool SwervesRound(const coverage::Ring& hole);

// A route driven as rest-to-rest moves and judged on its simulated samples (Executor::Confine).
// Two waypoints in a row give way to one where the lines into and out of them meet, where that
// stays admissible and the moves take less time (a column's many-sided hole puts a waypoint at
// every vertex, and each costs a stop); a leg that strays is laid again in halves, the machine
// stopping and aiming anew half way, up to kLegSplits times. Refused where a move has no room,
// part of it laid.
Moved Follow(Executor& ex, const SiteSetting& s, const Route& route, SegmentRole role, int pass,
             double speed);

// The route from where the machine is to `to` (RoutePlanner::Plan).
Route RouteFrom(const Executor& ex, const SiteSetting& s, const coverage::Pose2& to,
                bool goal_heading_matters);

// Whether the straight move from a to b keeps the centre admissible (coverage's link test).
bool StraightIsClear(coverage::Point2 a, coverage::Point2 b, const coverage::Region& admissible);

// Whether a machine state keeps the planned clearance margin_m at its heading: its centre on the
// admissible centres, or else both disc centres (L either side of it, across the heading) on
// coverage::DiscCentres, each to kStrayTolerance_m. The disc centres are computed the first time
// a state is off the admissible centres (most plans never ask). The function holds references
// to `site` and `admissible`, which must outlive it.
std::function<bool(const dynamics::State&)> FitsAtHeading(const coverage::Site& site,
                                                          const coverage::Footprint& footprint,
                                                          double margin_m,
                                                          const coverage::Region& admissible);

// Whether p lies in the region or within tolerance_m of its boundary.
bool WithinRegion(const coverage::Region& region, coverage::Point2 p, double tolerance_m);

// The admissible centre nearest to p: p itself, or a point a millimetre inside the closest
// point of the region's boundary.
coverage::Point2 NearestAdmissible(const coverage::Region& region, coverage::Point2 p);

// How far p is from the polygon (0 inside it).
double DistanceTo(const coverage::PolygonWithHoles& polygon, coverage::Point2 p);

// The bearing of the edge of the region's boundary nearest p (0 if it has none).
double NearestEdgeBearing(const coverage::Region& region, coverage::Point2 p);

// A ring's corner v between a and b: the unit normal to the left of the edge a→v, and the unit
// bisector of the left normals of a→v and v→b (the way into a counter-clockwise ring); none
// where an edge has no length or the ring folds back on itself at v.
struct Corner {
  coverage::Point2 normal_in, bisector;
};
std::optional<Corner> CornerAt(coverage::Point2 a, coverage::Point2 v, coverage::Point2 b);

// Whether a quarter turn either way fits where the machine is (tried, then taken back).
bool CanTurn(Executor& ex, int pass);

// The straight link from the end of lane `a` to the start of lane `b` (run the other way), if
// one keeps the centre admissible. Where the lanes end on a boundary that bends away from them,
// round a column or into a reflex corner, the chord between the two ends cuts across it; the
// link is then moved back from the boundary, square across the lanes, until it clears, and the
// two lane ends are pulled back to it, by at most kMaxPullBack_m. The turns in place at the
// link's ends still sweep the reach round them, so the lane ends stay finished, and the
// machine turns in three moves instead of following a route round the boundary's vertices.
std::optional<coverage::Link> LinkBetween(coverage::Lane* a, coverage::Lane* b,
                                          const coverage::Region& admissible);

// One way of running a strip: its lanes in running order, and the links between them.
struct CellWay {
  std::vector<coverage::Lane> lanes;
  std::vector<std::optional<coverage::Link>> link_after;  // lane i to lane i+1, if straight
};
// A strip's four ways: lanes in order or reversed, each run either way.
std::vector<CellWay> WaysOf(const std::vector<coverage::Lane>& lanes,
                            const coverage::Region& admissible);
coverage::Pose2 EntryOf(const CellWay& w);
coverage::Pose2 ExitOf(const CellWay& w);

// Splits a pass's lanes into strips that can be run back and forth without a detour. Where a
// column breaks the admissible slice, coverage lays several lanes at one offset, and the
// decomposition puts the pieces between two columns in different cells; run in coverage's order
// the machine would cross the column at every turn, and run cell by cell it would drive a
// transit for every piece. A strip takes one lane per offset, each the lane that overlaps the
// strip's previous lane most along the lane direction, whichever cell it is in, as long as the
// machine can turn from one to the other at both ends (`joinable`: a turn round a column's end
// is fine, a detour round a wall is not); lanes in a strip alternate direction. Strips are then
// ordered like cells (ordering.h).
using Joinable = std::function<bool(const coverage::Lane& before, const coverage::Lane& after)>;
std::vector<std::vector<coverage::Lane>> SplitIntoStrips(const std::vector<coverage::Lane>& lanes,
                                                         double sweep_angle_rad, double spacing,
                                                         const Joinable& joinable);

// A corridor for shuttling (PassPlanner::Shuttle): admissible centres of one piece without
// holes, at most 1.5 m across their longest edge (whose start is `o` and direction (ux, uy)),
// with a line kEdgeInsetThreePoint_m inside each long side: sides[0] lowest offset t along the
// left normal, sides[1] highest, each with the stretch [lo, hi] along the edge that lies inside
// the admissible centres, kEdgeInsetThreePoint_m in from its ends, and at least 2 m long.
struct Corridor {
  coverage::Point2 o;
  double ux = 1.0, uy = 0.0;
  struct Side {
    double t = 0.0, lo = 0.0, hi = 0.0;
  };
  Side sides[2];
};
std::optional<Corridor> CorridorOf(const coverage::Region& admissible);

std::string CellName(int pass, int cell);  // "pass 1 cell 4"

}  // namespace trowel::planner::internal
