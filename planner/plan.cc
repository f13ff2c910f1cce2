#include "planner/plan.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "coverage/verification.h"
#include "dynamics/steady_state.h"
#include "planner/check.h"
#include "planner/ordering.h"
#include "planner/routes.h"

namespace trowel::planner {
namespace {

using coverage::Lane;
using coverage::Link;

constexpr double kInf = std::numeric_limits<double>::infinity();

// One way of running a strip: its lanes in running order, and the links between them.
struct CellWay {
  std::vector<Lane> lanes;
  std::vector<std::optional<Link>> link_after;  // link from lane i to lane i+1, if straight
};

// A lane that ends in a U-turn stops running straight this far before its end: the turn's own
// sweep (the discs swing forward round the centre as it yaws) finishes the lane's last stretch.
// Measured on the rectangle: per-pass coverage stays 99.99–100 % (0.45 m starts to leave patches).
constexpr double kUTurnEarly_m = 0.3;

// Turning in place, the headland layout is tried only where the admissible centres have at most
// this many holes, each with an edging run of its own. Measured with 2 passes, duration over the
// ideal (PlanMetrics::ideal_duration_s), standard layout alone and with the headland layout tried
// too: l_shape (1 column) 1.753 and 1.232, curved_edge (1 column) 1.490 and 1.307, deck_with_holes
// (6 holes) 1.932 and 1.690. The warehouse bay (15 columns) kept the standard layout in both
// passes, and trying the headland layout there tripled the planning time.
constexpr size_t kMaxHeadlandHoles = 8;

// How far inside the admissible centres' boundary an edging run (and a corridor's shuttle line)
// is driven. The admissible centres keep the planned clearance already (PlanOptions::clearance_m),
// so turning in place this only keeps the run's corners off the boundary itself, where the
// ring's own vertex put a disc on the edge to rounding; what it leaves between the run's swath
// and the reachable region's edge is a strip this wide, so it is kept small. A three-point turn
// swings a little to the side and needs more: at 3 mm every corner turn of the rectangle's run
// found no room.
constexpr double kEdgeInset_m = 0.003;
constexpr double kEdgeInsetThreePoint_m = 0.005;
// How far an edging run's corner is moved in, step by step, when the turn there finds no room.
constexpr double kCornerPullIn_m[] = {0.0, 0.015, 0.04, 0.1};

// Largest distance a lane end is pulled back so that the straight link to the next lane clears
// the region's boundary (see LinkBetween).
constexpr double kMaxPullBack_m = 0.45;

// The straight link from the end of lane `a` to the start of lane `b` (run the other way), if
// one keeps the centre admissible. Where the lanes end on a boundary that bends away from them,
// round a column or into a reflex corner, the chord between the two ends cuts across it; the
// link is then moved back from the boundary, square across the lanes, until it clears, and the
// two lane ends are pulled back to it, by at most kMaxPullBack_m. The turns in place at the
// link's ends still sweep the reach round them, so the lane ends stay finished, and the
// machine turns in three moves instead of following a route round the boundary's vertices.
// Whether the straight move from a to b keeps the centre admissible (coverage's link test).
bool StraightIsClear(coverage::Point2 a, coverage::Point2 b, const coverage::Region& admissible) {
  Lane before, after;
  before.end = a;
  after.start = b;
  return !coverage::LinkLanes({before, after}, admissible).empty();
}

std::optional<Link> LinkBetween(Lane* a, Lane* b, const coverage::Region& admissible) {
  auto straight = [&](coverage::Point2 from, coverage::Point2 to) {
    return StraightIsClear(from, to, admissible);
  };
  if (straight(a->end, b->start)) return Link{a->end, b->start, a->pass, a->cell, 0};
  const double length = a->length_m();
  if (!(length > 0.0)) return std::nullopt;
  const double dx = (a->end.x_m - a->start.x_m) / length, dy = (a->end.y_m - a->start.y_m) / length;
  auto along = [&](coverage::Point2 p) { return p.x_m * dx + p.y_m * dy; };
  const double s_a = along(a->end), s_b = along(b->start);
  for (const double back : {0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.45}) {
    const double s = std::min(s_a, s_b) - back;
    const double pull_a = s_a - s, pull_b = s_b - s;
    if (pull_a > kMaxPullBack_m || pull_b > kMaxPullBack_m) break;
    if (pull_a > a->length_m() - 0.5 || pull_b > b->length_m() - 0.5) break;
    const coverage::Point2 from{a->end.x_m - pull_a * dx, a->end.y_m - pull_a * dy};
    const coverage::Point2 to{b->start.x_m - pull_b * dx, b->start.y_m - pull_b * dy};
    if (straight(from, to)) {
      a->end = from;
      b->start = to;
      return Link{from, to, a->pass, a->cell, 0};
    }
  }
  return std::nullopt;
}

std::vector<CellWay> WaysOf(const std::vector<Lane>& lanes, const coverage::Region& admissible) {
  std::vector<CellWay> ways;
  for (int w = 0; w < 4; ++w) {
    CellWay way;
    way.lanes = lanes;
    if (w & 1) std::reverse(way.lanes.begin(), way.lanes.end());
    if (w & 2)
      for (Lane& l : way.lanes) std::swap(l.start, l.end);
    way.link_after.assign(way.lanes.size(), std::nullopt);
    for (size_t i = 0; i + 1 < way.lanes.size(); ++i) {
      way.link_after[i] = LinkBetween(&way.lanes[i], &way.lanes[i + 1], admissible);
      if (way.link_after[i]) way.link_after[i]->lane_before = static_cast<int>(i);
    }
    ways.push_back(std::move(way));
  }
  return ways;
}

// Splits a pass's lanes into strips that can be run back and forth without a detour. Where a
// column breaks the admissible slice, coverage lays several lanes at one offset, and the
// decomposition puts the pieces between two columns in different cells; run in coverage's order
// the machine would cross the column at every turn, and run cell by cell it would drive a
// transit for every piece. A strip takes one lane per offset, each the lane that overlaps the
// strip's previous lane most along the lane direction, whichever cell it is in, as long as the
// machine can turn from one to the other at both ends (`joinable`: a turn round a column's end
// is fine, a detour round a wall is not); lanes in a strip alternate direction. Strips are then
// ordered like cells (ordering.h).
using Joinable = std::function<bool(const Lane& before, const Lane& after)>;
std::vector<std::vector<Lane>> SplitIntoStrips(const std::vector<Lane>& lanes,
                                               double sweep_angle_rad, double spacing,
                                               const Joinable& joinable) {
  const double dx = std::cos(sweep_angle_rad), dy = std::sin(sweep_angle_rad);
  struct Placed {
    Lane lane;
    double offset, low, high;
  };
  std::vector<Placed> placed;
  for (const Lane& l : lanes) {
    const double a = l.start.x_m * dx + l.start.y_m * dy, b = l.end.x_m * dx + l.end.y_m * dy;
    placed.push_back({l, -l.start.x_m * dy + l.start.y_m * dx, std::min(a, b), std::max(a, b)});
  }
  std::stable_sort(placed.begin(), placed.end(), [](const Placed& p, const Placed& q) {
    return p.offset < q.offset - 1e-6 || (std::fabs(p.offset - q.offset) <= 1e-6 && p.low < q.low);
  });
  // Both lanes along +sweep direction, as a strip would run them one after the other.
  auto along = [&](const Placed& p) {
    Lane l = p.lane;
    if ((l.end.x_m - l.start.x_m) * dx + (l.end.y_m - l.start.y_m) * dy < 0)
      std::swap(l.start, l.end);
    return l;
  };
  std::vector<std::vector<Placed>> strips;
  for (const Placed& p : placed) {
    int best = -1;
    double best_overlap = 0.0;
    for (size_t s = 0; s < strips.size(); ++s) {
      const Placed& last = strips[s].back();
      if (p.offset - last.offset < 1e-6) continue;           // one lane per offset in a strip
      if (p.offset - last.offset > 1.5 * spacing) continue;  // only the next offset continues
      const double overlap = std::min(p.high, last.high) - std::max(p.low, last.low);
      const double shorter = std::min(p.high - p.low, last.high - last.low);
      // Ends close at both sides, so that the turns between them are short.
      const bool ends_meet = std::fabs(p.low - last.low) <= 2.0 * spacing &&
                             std::fabs(p.high - last.high) <= 2.0 * spacing;
      if (overlap > 0.5 * shorter && overlap > best_overlap && ends_meet &&
          (p.lane.cell == last.lane.cell || joinable(along(last), along(p)))) {
        best = static_cast<int>(s);
        best_overlap = overlap;
      }
    }
    if (best < 0) {
      strips.push_back({p});
    } else {
      strips[best].push_back(p);
    }
  }
  std::vector<std::vector<Lane>> out;
  for (const auto& strip : strips) {
    std::vector<Lane> run;
    for (size_t i = 0; i < strip.size(); ++i) {
      Lane l = strip[i].lane;
      // Alternate: even lanes along +sweep direction, odd ones back.
      const bool forward = (l.end.x_m - l.start.x_m) * dx + (l.end.y_m - l.start.y_m) * dy > 0;
      if (forward != (i % 2 == 0)) std::swap(l.start, l.end);
      run.push_back(l);
    }
    out.push_back(std::move(run));
  }
  return out;
}

TourPose EntryOf(const CellWay& w) {
  const Lane& l = w.lanes.front();
  return {l.start.x_m, l.start.y_m, l.heading_rad()};
}
TourPose ExitOf(const CellWay& w) {
  const Lane& l = w.lanes.back();
  return {l.end.x_m, l.end.y_m, l.heading_rad()};
}

std::string CellName(int pass, int cell) {
  return "pass " + std::to_string(pass) + " cell " + std::to_string(cell);
}

// A ring's corner v between a and b: the unit normal to the left of the edge a→v, and the unit
// bisector of the left normals of a→v and v→b (the way into a counter-clockwise ring); none
// where an edge has no length or the ring folds back on itself at v.
struct Corner {
  coverage::Point2 normal_in, bisector;
};
std::optional<Corner> CornerAt(coverage::Point2 a, coverage::Point2 v, coverage::Point2 b) {
  auto left_normal = [](coverage::Point2 p, coverage::Point2 q) -> std::optional<coverage::Point2> {
    const double l = std::hypot(q.x_m - p.x_m, q.y_m - p.y_m);
    if (!(l > 1e-12)) return std::nullopt;
    return coverage::Point2{-(q.y_m - p.y_m) / l, (q.x_m - p.x_m) / l};
  };
  const std::optional<coverage::Point2> n1 = left_normal(a, v), n2 = left_normal(v, b);
  if (!n1 || !n2) return std::nullopt;
  const coverage::Point2 m{n1->x_m + n2->x_m, n1->y_m + n2->y_m};
  const double l = std::hypot(m.x_m, m.y_m);
  if (!(l > 1e-9)) return std::nullopt;
  return Corner{*n1, {m.x_m / l, m.y_m / l}};
}

// How many corners an edging run that is stuck goes back to find one where it can turn.
constexpr size_t kStuckBacktrack = 6;

// Whether a quarter turn either way fits where the machine is (tried, then taken back).
bool CanTurn(Executor& ex, int pass) {
  const Executor::Mark here = ex.mark();
  for (const double quarter : {0.5 * dynamics::kPi, -0.5 * dynamics::kPi}) {
    bool fits = true;
    try {
      ex.RotateBy(quarter, SegmentRole::kTurn, pass);
    } catch (const NoTurnHere&) {
      fits = false;
    }
    ex.Rollback(here);
    if (fits) return true;
  }
  return false;
}

// How many times a route's leg that strays is split in two and driven again (see `leg`).
constexpr int kLegSplits = 3;

// How far a sample may stray outside the admissible centres (which keep the planned clearance)
// before the move that laid it is not kept: rounding, and lane ends laid on the boundary itself.
constexpr double kStrayTolerance_m = 5e-4;

// Whether p lies in the region or within tolerance_m of its boundary.
bool WithinRegion(const coverage::Region& region, coverage::Point2 p, double tolerance_m) {
  if (coverage::Contains(region, p)) return true;
  for (const coverage::PolygonWithHoles& polygon : region) {
    auto near = [&](const coverage::Ring& ring) {
      const auto& q = ring.points;
      for (size_t i = 0; i < q.size(); ++i)
        if (coverage::DistanceToSegment(p, q[i], q[(i + 1) % q.size()]) <= tolerance_m) return true;
      return false;
    };
    if (near(polygon.outer)) return true;
    for (const coverage::Ring& hole : polygon.holes)
      if (near(hole)) return true;
  }
  return false;
}

// The admissible centre nearest to p: p itself, or a point a millimetre inside the closest
// point of the region's boundary.
coverage::Point2 NearestAdmissible(const coverage::Region& region, coverage::Point2 p) {
  if (coverage::Contains(region, p)) return p;
  coverage::Point2 best = p;
  double best_d = kInf;
  auto visit = [&](const coverage::Ring& ring) {
    const auto& q = ring.points;
    for (size_t i = 0; i < q.size(); ++i) {
      const coverage::Point2 a = q[i], b = q[(i + 1) % q.size()];
      const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m, len2 = dx * dx + dy * dy;
      const double t =
          len2 > 0 ? std::clamp(((p.x_m - a.x_m) * dx + (p.y_m - a.y_m) * dy) / len2, 0.0, 1.0)
                   : 0.0;
      const coverage::Point2 c{a.x_m + t * dx, a.y_m + t * dy};
      const double d = std::hypot(c.x_m - p.x_m, c.y_m - p.y_m);
      if (d < best_d) {
        best_d = d;
        best = c;
      }
    }
  };
  for (const auto& polygon : region) {
    visit(polygon.outer);
    for (const auto& hole : polygon.holes) visit(hole);
  }
  for (int k = 0; k < 16; ++k) {
    const double a = 2.0 * dynamics::kPi * k / 16.0;
    const coverage::Point2 inside{best.x_m + 1e-3 * std::cos(a), best.y_m + 1e-3 * std::sin(a)};
    if (coverage::Contains(region, inside)) return inside;
  }
  return best;
}

// How far p is from the polygon (0 inside it).
double DistanceTo(const coverage::PolygonWithHoles& polygon, coverage::Point2 p) {
  if (coverage::Contains(polygon, p)) return 0.0;
  double best = kInf;
  auto visit = [&](const coverage::Ring& ring) {
    const auto& q = ring.points;
    for (size_t i = 0; i < q.size(); ++i) {
      best = std::min(best, coverage::DistanceToSegment(p, q[i], q[(i + 1) % q.size()]));
    }
  };
  visit(polygon.outer);
  for (const auto& hole : polygon.holes) visit(hole);
  return best;
}

// The bearing of the edge of the region's boundary nearest p (0 if it has none).
double NearestEdgeBearing(const coverage::Region& region, coverage::Point2 p) {
  double best_d = kInf, bearing = 0.0;
  auto visit = [&](const coverage::Ring& ring) {
    const auto& q = ring.points;
    for (size_t i = 0; i < q.size(); ++i) {
      const coverage::Point2 a = q[i], b = q[(i + 1) % q.size()];
      if (a.x_m == b.x_m && a.y_m == b.y_m) continue;
      const double d = coverage::DistanceToSegment(p, a, b);
      if (d < best_d) {
        best_d = d;
        bearing = std::atan2(b.y_m - a.y_m, b.x_m - a.x_m);
      }
    }
  };
  for (const auto& polygon : region) {
    visit(polygon.outer);
    for (const auto& hole : polygon.holes) visit(hole);
  }
  return bearing;
}

// Uncovered patches worth a trip: any above kMopUpPatch_m2, which a finisher would see; while the
// pass is short of kMopUpTargetRatio, also the small ones down to kMopUpNoise_m2 (below that a
// patch is raster noise along an edge).
constexpr double kMopUpPatch_m2 = 0.25;
constexpr double kMopUpNoise_m2 = 0.02;
constexpr double kMopUpTargetRatio = 0.997;
// Larger patches get a mop-up target every reach across them, not only at their centre (about
// what one full turn in place finishes of a patch it is in: half the disc of radius L + R2 on the
// reference machine).
constexpr double kMopUpOneTurn_m2 = 1.25;

// What a lift from one piece of the slab to another (Executor::Lift) costs in the plan's
// duration: an estimate of a crew or a crane setting the machine down elsewhere, not a measure.
constexpr double kLift_s = 300.0;

// Stabs of the mop-up without turns in place (stab_up in PlanSite): the patches' samples every
// kStabGrid_m; for each sample, stabs ending at the admissible centre nearest it and at up to
// kStabEnds more (nearest the samples about it, kStabEndSpacing_m apart), on kStabHeadings
// headings, ended kStabPullBack_m short of the admissible centres' edge, kStabShortest_m to
// kStabLength_m long (their clearance sampled every kStabStep_m); a sample counts as swept
// kStabSweepMargin_m inside a disc's swath, and a stab sweeping fewer than kStabLeast is not
// tried. The best kStabCandidates of them are tried, at most
// kStabTries in all per round, kStabRounds rounds.
constexpr double kStabGrid_m = 0.1;
constexpr size_t kStabEnds = 6;
constexpr double kStabEndSpacing_m = 0.15;
constexpr int kStabHeadings = 24;
constexpr double kStabPullBack_m = 0.02;
constexpr double kStabShortest_m = 0.3;
constexpr double kStabLength_m = 2.5;
constexpr double kStabAlongEdge_m = 6.0;
constexpr double kStabLongest_m = 8.0;
constexpr double kStabLike_m = 0.3;  // stabs whose ends are this near are alike
constexpr double kStabEdgeInset_m = 0.01;
constexpr double kStabStep_m = 0.05;
constexpr double kStabSweepMargin_m = 0.03;
constexpr double kStabRoom_m = 0.05;
// Where, along the line of the heading the stabs began with, the machine turns back onto it.
constexpr double kStabReturnTurnAt_m[] = {0.0, -1.5, -3.0, 1.5, 3.0};
constexpr size_t kStabCandidates = 4;
constexpr int kStabTries = 60;
constexpr int kStabLeast = 4;  // samples a stab must sweep to be worth its drive
constexpr int kStabRounds = 2;

// Whether a way of driving a pass (its coverage ratio and the time it ends) beats another: one
// that finishes the pass (kMopUpTargetRatio) beats one that does not; of two that do, the faster;
// of two that do not, the one that covers more.
bool Better(double ratio, double end_s, double other_ratio, double other_end_s) {
  const bool done = ratio >= kMopUpTargetRatio, other_done = other_ratio >= kMopUpTargetRatio;
  if (done != other_done) return done;
  return done ? end_s < other_end_s : ratio > other_ratio;
}

// "feature 2 ("ramp"): entry (0, 1) is closer than the machine's reach ..."
std::string EntryNotAdmissible(const coverage::Site& site, const coverage::Footprint& footprint) {
  const std::string where =
      coverage::DescribeFeature(site.entry_feature_index, site.entry_name, "entry");
  char message[300];
  std::snprintf(message, sizeof message,
                ": entry (%g, %g) is closer than the machine's reach (L + R2 = %g m) to the "
                "slab's edge or to an obstacle: set down there, a disc would be off the slab or "
                "over the obstacle",
                site.entry->x_m, site.entry->y_m, footprint.reach_m());
  return where + message;
}

// A corridor for shuttling (see `shuttle` in PlanSite): admissible centres of one piece without
// holes, at most 1.5 m across their longest edge (whose start is `o` and direction (ux, uy)),
// with a line kEdgeInsetThreePoint_m inside each long side: sides[0] lowest offset t along the left
// normal, sides[1] highest, each with the stretch [lo, hi] along the edge that lies inside the
// admissible centres, kEdgeInsetThreePoint_m in from its ends, and at least 2 m long.
struct Corridor {
  coverage::Point2 o;
  double ux = 1.0, uy = 0.0;
  struct Side {
    double t = 0.0, lo = 0.0, hi = 0.0;
  };
  Side sides[2];
};
std::optional<Corridor> CorridorOf(const coverage::Region& admissible) {
  if (admissible.size() != 1 || !admissible.front().holes.empty()) return std::nullopt;
  const auto& r = admissible.front().outer.points;
  auto length_of = [&](size_t j) {
    const coverage::Point2 a = r[j], b = r[(j + 1) % r.size()];
    return std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
  };
  size_t longest = 0;
  for (size_t i = 1; i < r.size(); ++i)
    if (length_of(i) > length_of(longest)) longest = i;
  const double length = length_of(longest);
  if (!(length > 0.0)) return std::nullopt;
  Corridor c;
  c.o = r[longest];
  const coverage::Point2 b = r[(longest + 1) % r.size()];
  c.ux = (b.x_m - c.o.x_m) / length;
  c.uy = (b.y_m - c.o.y_m) / length;
  auto s_of = [&](coverage::Point2 p) {
    return (p.x_m - c.o.x_m) * c.ux + (p.y_m - c.o.y_m) * c.uy;
  };
  auto t_of = [&](coverage::Point2 p) {
    return (p.x_m - c.o.x_m) * -c.uy + (p.y_m - c.o.y_m) * c.ux;
  };
  double t_min = kInf, t_max = -kInf;
  for (const auto& q : r) {
    t_min = std::min(t_min, t_of(q));
    t_max = std::max(t_max, t_of(q));
  }
  if (!(t_max - t_min <= 1.5) || t_max - t_min < 0.04) return std::nullopt;
  // The stretch of the line at offset t inside the ring: the longest run between crossings.
  auto stretch = [&](double t, Corridor::Side* side) {
    std::vector<double> cuts;
    for (size_t i = 0; i < r.size(); ++i) {
      const coverage::Point2 a = r[i], e = r[(i + 1) % r.size()];
      const double ta = t_of(a) - t, te = t_of(e) - t;
      if ((ta > 0) == (te > 0)) continue;
      const double f = ta / (ta - te);
      cuts.push_back(s_of({a.x_m + f * (e.x_m - a.x_m), a.y_m + f * (e.y_m - a.y_m)}));
    }
    std::sort(cuts.begin(), cuts.end());
    side->t = t;
    side->lo = kInf;
    side->hi = -kInf;
    for (size_t i = 0; i + 1 < cuts.size(); i += 2)
      if (cuts[i + 1] - cuts[i] > side->hi - side->lo) {
        side->lo = cuts[i] + kEdgeInsetThreePoint_m;
        side->hi = cuts[i + 1] - kEdgeInsetThreePoint_m;
      }
    return side->hi - side->lo > 2.0;
  };
  if (!stretch(t_min + kEdgeInsetThreePoint_m, &c.sides[0]) ||
      !stretch(t_max - kEdgeInsetThreePoint_m, &c.sides[1]))
    return std::nullopt;
  return c;
}

// Sets the plan's status (plan.h, PlanStatus) at the very end. Each pass is judged by the
// check's own measure of its coverage (CheckPlan with options.min_coverage; the planner's raster
// is shown beside it): one issue per pass short of it (how much, where, why; folded into the
// pass's "has no lanes" issue where there is one), and one for any other failure of the check.
void SetStatus(const coverage::Site& site, const std::vector<coverage::TimedPose>& poses,
               const coverage::Footprint& footprint, const std::vector<std::string>& short_why,
               const std::vector<int>& not_planned_issue, Plan* plan) {
  PlanMetrics& m = plan->metrics;
  const double need = plan->options.min_coverage;
  CheckOptions check_options;
  check_options.min_coverage_ratio = need;
  const CheckReport report = CheckPlan(site, RecordOf(*plan), check_options);
  // The coverage figures a plan claims are the check's, measured on its own replay of the
  // commands against its own reachable region (exact along rows 2 mm apart): the planner's
  // raster (5 cm cells) guides the mop-up, but cannot see the strip a disc kept off an edge
  // leaves, so it is kept only in the issues below.
  const PlanMetrics raster = m;
  if (report.passes.size() == m.passes.size()) {
    m.reachable_area_m2 = report.reachable_area_m2;
    m.covered_area_m2 = report.covered_area_m2;
    m.coverage_ratio = report.coverage_ratio;
    for (size_t k = 0; k < m.passes.size(); ++k) {
      m.passes[k].covered_area_m2 = report.passes[k].covered_area_m2;
      m.passes[k].coverage_ratio = report.passes[k].coverage_ratio;
    }
  }
  std::vector<std::string> shortfalls;
  if (plan->segments.empty()) {
    const std::string none = "the plan has no segment: the machine is not driven at all";
    plan->issues.push_back({-1, -1, none});
    shortfalls.push_back(none);
  }
  for (const PassMetrics& p : raster.passes) {
    const int k = p.pass;
    const bool checked = k < static_cast<int>(report.pass_coverage_ratio.size());
    const double ratio = checked ? report.pass_coverage_ratio[k] : p.coverage_ratio;
    if (ratio >= need) continue;  // the check's measure decides
    // What the pass leaves, from its own trajectory on its own.
    // (A pass driven piece by piece is taken up again where the machine is set down.)
    std::vector<coverage::TimedPose> own;
    for (size_t i = 0; i < poses.size(); ++i) {
      const coverage::TimedPose& q = poses[i];
      if (q.pass != k) continue;
      const bool resumed = q.set_down || (i > 0 && poses[i - 1].pass != k && !own.empty());
      own.push_back({q.t_s, q.x_m, q.y_m, q.heading_rad, 0, resumed});
    }
    // Patches above raster noise (kMopUpNoise_m2), the largest three named by their centre.
    const coverage::Region left =
        own.empty()
            ? plan->coverage.region.reachable
            : coverage::VerifyCoverage(plan->coverage.region.reachable, own, footprint).uncovered;
    std::vector<std::pair<double, coverage::Point2>> patches;
    for (const coverage::PolygonWithHoles& patch : left) {
      const double area = coverage::Area(patch);
      if (area < kMopUpNoise_m2) continue;
      coverage::Point2 centre{0, 0};
      for (const coverage::Point2& q : patch.outer.points)
        centre = {centre.x_m + q.x_m, centre.y_m + q.y_m};
      const double n = static_cast<double>(std::max<size_t>(1, patch.outer.points.size()));
      patches.push_back({area, {centre.x_m / n, centre.y_m / n}});
    }
    std::stable_sort(patches.begin(), patches.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    std::string where = ", in slivers under 0.02 m2 each";
    if (!patches.empty()) {
      where = ", " + std::to_string(patches.size()) + " patch" + (patches.size() == 1 ? "" : "es") +
              " of at least 0.02 m2 (";
      for (size_t i = 0; i < patches.size() && i < 3; ++i) {
        char one[100];
        std::snprintf(one, sizeof one, "%s%.2f m2 about (%.1f, %.1f)", i == 0 ? "" : ", ",
                      patches[i].first, patches[i].second.x_m, patches[i].second.y_m);
        where += one;
      }
      where += patches.size() > 3 ? ", ...)" : ")";
    }
    char message[400];
    std::snprintf(message, sizeof message,
                  "pass %d covers %.2f %% of the reachable slab (the planner's raster: %.2f %%), "
                  "short of the %.2f %% asked: %.2f m2 not covered%s",
                  k, 100.0 * ratio, 100.0 * p.coverage_ratio, 100.0 * need,
                  std::max(0.0, (1.0 - ratio) * m.reachable_area_m2), where.c_str());
    std::string text = message;
    bool others = false;
    for (const PlanIssue& issue : plan->issues) others |= issue.pass == k;
    if (k < static_cast<int>(not_planned_issue.size()) && not_planned_issue[k] >= 0) {
      PlanIssue& issue = plan->issues[not_planned_issue[k]];
      issue.message += "; it " + text.substr(text.find("covers"));
      shortfalls.push_back(issue.message);
      continue;
    }
    if (k < static_cast<int>(short_why.size()) && !short_why[k].empty())
      text += ": " + short_why[k];
    else if (others)
      text += " (the issues above for this pass say why)";
    else
      text += ": the lanes, turns and mop-up left it unfinished";
    plan->issues.push_back({k, -1, text});
    shortfalls.push_back(text);
  }
  // Coverage is judged above, pass by pass; any other failure of the check is one more issue
  // (but for a plan without segments, which is said already).
  const bool other_failure = !plan->segments.empty() && !(report.replay_ok && report.sampling_ok &&
                                                          report.contact_ok && report.turning_ok);
  if (other_failure || (!report.ok() && shortfalls.empty())) {
    std::string failed = "the check fails it";
    if (!report.first_violation.empty()) failed += ": " + report.first_violation;
    plan->issues.push_back({-1, -1, failed});
    shortfalls.push_back(failed);
  }
  if (shortfalls.empty()) {
    plan->status = PlanStatus::kComplete;
    char message[200];
    std::snprintf(message, sizeof message,
                  "complete: every pass covers at least %.2f %% of the reachable slab and the "
                  "check passes",
                  100.0 * need);
    plan->status_message = message;
  } else {
    plan->status = PlanStatus::kIncomplete;
    plan->status_message = "incomplete: " + shortfalls.front();
    if (shortfalls.size() > 1)
      plan->status_message += " (and " + std::to_string(shortfalls.size() - 1) + " more)";
  }
}

}  // namespace

bool PlanOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (passes < 1 || passes > 32) return fail("passes must be between 1 and 32");
  if (!std::isfinite(overlap) || overlap < 0.0 || overlap >= 1.0)
    return fail("overlap must be in [0, 1)");
  if (sweep_angle_rad && !std::isfinite(*sweep_angle_rad))
    return fail("sweep angle must be finite");
  if (lane_speed_mps && (!std::isfinite(*lane_speed_mps) || !(*lane_speed_mps > 0.0)))
    return fail("lane speed must be a positive number");
  if (!std::isfinite(min_coverage) || !(min_coverage > 0.0) || min_coverage > 1.0)
    return fail("min_coverage must be in (0, 1]");
  if (!std::isfinite(clearance_m) || clearance_m < 0.01 || clearance_m > 0.5)
    return fail("clearance_m must be in [0.01, 0.5] m");
  dynamics::SimulationOptions sim{step_s, sample_period_s};
  std::string why;
  if (!sim.IsValid(&why)) return fail(why);
  if (sample_period_s > 0.1 + 1e-12)
    return fail("sample_period_s must be at most 0.1 s (the plan format, docs/formats.md)");
  return true;
}

coverage::Footprint CoverageFootprintOf(const dynamics::Machine& m) {
  coverage::Footprint f;
  f.disc_radius_m = m.ring_outer_radius_m;
  f.half_spacing_m = m.disc_half_spacing_m;
  return f;
}

Plan PlanSite(const coverage::Site& site, const dynamics::Machine& machine,
              const PlanOptions& options, const PlanProgress& progress) {
  const auto clock_start = std::chrono::steady_clock::now();
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("plan options: " + error);
  if (!dynamics::ValidateMachine(machine, &error)) throw std::invalid_argument(error);
  const double v_max = dynamics::MaxSpeed(machine);
  const double lane_speed = options.lane_speed_mps.value_or(v_max);
  if (lane_speed > v_max * (1.0 + 1e-12)) {
    std::ostringstream m;
    m << "lane speed " << lane_speed << " m/s exceeds the machine's v_max = " << v_max << " m/s";
    throw std::invalid_argument(m.str());
  }
  // Progress at each stage, and `poll` from the loops inside them (the units of work of
  // PlanProgress in plan.h). Every poll asks `progress`, with no clock in between: the polls of a
  // plan depend on its inputs alone, so a cancellation (a deadline, a client gone) stops the
  // planner after an amount of work that tests can count rather than time.
  double last_fraction = 0.0;
  std::string last_stage;
  auto report = [&](double fraction, const std::string& stage) {
    // Never backwards, though a pass may be driven more than once.
    fraction = std::max(fraction, last_fraction);
    last_fraction = fraction;
    last_stage = stage;
    if (progress && !progress(fraction, stage)) throw PlanCancelled();
  };
  auto poll = [&]() { report(last_fraction, last_stage); };

  Plan plan;
  plan.site_name = site.name;
  plan.machine = machine;
  plan.options = options;
  plan.lane_speed_mps = lane_speed;

  report(0.0, "coverage");
  const coverage::Footprint footprint = CoverageFootprintOf(machine);
  coverage::CoverageOptions co;
  co.passes = options.passes;
  co.overlap = options.overlap;
  co.cross_passes = options.cross_passes;
  co.sweep_angle_rad = options.sweep_angle_rad;
  // The planner drives its own turns (quarter turns and links) and mops up what they leave, so
  // coverage's perimeter runs and lane-swath estimate are not used: the trajectory is verified.
  co.perimeter_runs = false;
  co.verify_lanes = false;
  co.checkpoint = poll;
  co.clearance_m = options.clearance_m;
  plan.coverage = coverage::PlanCoverage(site, footprint, co);
  const coverage::Region& admissible = plan.coverage.region.admissible_centres;
  const double lane_spacing = coverage::LaneSpacing_m(footprint, {options.overlap});

  // A slab with no room for the machine anywhere has no plan, not an empty one that starts off
  // the slab (found by tests/fuzz/pipeline_fuzz with a slab smaller than the machine).
  if (admissible.empty() || admissible.front().outer.points.empty()) {
    char message[300];
    std::snprintf(message, sizeof message,
                  ": the machine fits nowhere on this slab: it needs a circle of radius L + R2 = "
                  "%g m clear of the slab's edge and of every obstacle (grown by its clearance)",
                  footprint.reach_m());
    throw std::invalid_argument(
        coverage::DescribeFeature(site.pour_feature_index, site.pour_name, "pour") + message);
  }

  // The machine is set down at the entry, so it must fit there: a centre outside the admissible
  // region puts a disc off the slab or over an obstacle before the plan has begun (found by
  // tests/fuzz/pipeline_fuzz with an entry on the slab's edge).
  if (site.entry && !coverage::Contains(admissible, {site.entry->x_m, site.entry->y_m}))
    throw std::invalid_argument(EntryNotAdmissible(site, footprint));

  // A slab whose admissible centres are several pieces (apart where the slab is narrower than
  // the machine, or an obstacle closes a gap) is planned piece by piece: all passes on the piece
  // the machine is set down on (the entry's, or without an entry the largest), then it is
  // lifted (Executor::Lift) to the nearest piece not yet done, and so on. No drive joins two
  // pieces, so a lift is the only way there; each costs kLift_s in the plan's duration.
  std::vector<size_t> pieces;
  {
    std::vector<char> done(admissible.size(), 0);
    size_t first = 0;
    double largest = -1.0;
    for (size_t i = 0; i < admissible.size(); ++i) {
      const bool holds_entry = site.entry && coverage::Contains(coverage::Region{admissible[i]},
                                                                {site.entry->x_m, site.entry->y_m});
      const double area = coverage::Area(admissible[i]);
      if (holds_entry || (!site.entry && area > largest)) {
        first = i;
        largest = area;
        if (holds_entry) break;
      }
    }
    auto centre_of = [&](size_t i) {
      const coverage::Box2 b = coverage::Bounds(coverage::Region{admissible[i]});
      return coverage::Point2{0.5 * (b.min_x_m + b.max_x_m), 0.5 * (b.min_y_m + b.max_y_m)};
    };
    for (size_t next = first; pieces.size() < admissible.size();) {
      pieces.push_back(next);
      done[next] = 1;
      const coverage::Point2 at = centre_of(next);
      double nearest = kInf;
      for (size_t i = 0; i < admissible.size(); ++i) {
        if (done[i]) continue;
        const coverage::Point2 c = centre_of(i);
        const double d = std::hypot(c.x_m - at.x_m, c.y_m - at.y_m);
        if (d < nearest) nearest = d, next = i;
      }
    }
  }

  // The headland layout of a piece of the admissible centres (with at most kMaxHeadlandHoles
  // holes, or any number without turns in place): each pass drives once round the edge of the
  // piece and round each of its holes (the edging runs: their swath finishes the slab's edge,
  // or an obstacle's, and the reach beside it), and its lanes are those coverage lays on the
  // piece as if it were the slab, so they stop a reach short of every edge and leave room to
  // U-turn at speed between them. Planned alongside the standard layout, pass by pass, and kept
  // where it is faster and finishes the pass. Without turns in place it is the only layout.
  auto headland_of = [&](const coverage::PolygonWithHoles& piece_centres) {
    std::optional<coverage::CoveragePlan> inner;
    if ((piece_centres.holes.size() <= kMaxHeadlandHoles || !options.rotation_in_place) &&
        !plan.coverage.passes.empty()) {
      // The admissible centres' outline and holes already keep a reach from every blockout and
      // obstacle, so the slab's own holes are left out, and the admissible centres' holes are
      // the virtual slab's blockouts: each gets an edging run of its own, and the lanes stop a
      // reach short of it. The obstacles stay, harmlessly (they lie inside those holes).
      coverage::Site headland_site = site;
      headland_site.pour = piece_centres;
      coverage::CoverageOptions ico = co;
      ico.clearance_m = 0.0;  // the virtual slab, the admissible centres, keeps the clearance
      ico.sweep_angle_rad = plan.coverage.passes.front().sweep_angle_rad;
      try {
        inner = coverage::PlanCoverage(headland_site, footprint, ico);
        if (inner->passes.size() != plan.coverage.passes.size()) inner.reset();
      } catch (const PlanCancelled&) {
        throw;
      } catch (const std::exception&) {
        inner.reset();  // nothing left inside the edging run, or geometry CGAL will not take
      }
    }
    return inner;
  };
  size_t piece = pieces.front();
  coverage::PolygonWithHoles headland_piece = admissible[piece];
  std::optional<coverage::CoveragePlan> inner = headland_of(headland_piece);

  report(0.15, "routes");
  RouteOptions ro;
  ro.speed_mps = v_max;
  ro.yaw_rate_radps = dynamics::MaxYawRate(machine);
  // Turning in place the machine stops on a route's corners exactly; a three-point turn ends
  // there to a few millimetres, so without it routes keep the router's usual margin.
  ro.margin_m = options.rotation_in_place ? 0.0 : RouteOptions{}.margin_m;
  const RoutePlanner router(admissible, ro);
  RouteTimes times(router);
  auto hop = [&](const TourPose& a, const TourPose& b) {
    poll();
    return times.Time({a.x_m, a.y_m, a.heading_rad}, {b.x_m, b.y_m, b.heading_rad}, true);
  };
  // No route is faster than the straight one, obstacles or not: no polyline is shorter, and none
  // turns less (its legs' bearings must include, or surround by more than a half turn, the
  // bearing from a to b, so its headings sweep at least from a's heading round to that bearing
  // and on to b's). In the open it is the route itself.
  auto hop_bound = [&](const TourPose& a, const TourPose& b) {
    return StopTurnGoTime({{a.x_m, a.y_m}, {b.x_m, b.y_m}}, a.heading_rad, b.heading_rad, true, ro);
  };

  // Where the machine is set down on a piece of the admissible centres without an entry there:
  // at the first lane of the first pass on the piece, or, without turns in place, on the
  // headland layout's edging run.
  auto set_down_on = [&](const coverage::PolygonWithHoles& piece_centres,
                         const std::optional<coverage::CoveragePlan>& piece_inner) {
    dynamics::State at;
    if (!options.rotation_in_place && piece_inner) {
      // Without turns in place every pass begins with the edging run round the piece (the
      // headland layout), and a three-point turn needs room ahead or behind, which a corner of
      // the centres does not leave: the machine is set down in the middle of their longest outer
      // edge, on the edging run's line, facing along the run (the outer ring runs
      // counter-clockwise, the centres on its left).
      const auto& r = piece_centres.outer.points;
      size_t longest = 0;
      auto length_of = [&](size_t i) {
        const coverage::Point2 a = r[i], b = r[(i + 1) % r.size()];
        return std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
      };
      for (size_t i = 1; i < r.size(); ++i)
        if (length_of(i) > length_of(longest)) longest = i;
      const coverage::Point2 a = r[longest], b = r[(longest + 1) % r.size()];
      const double len = length_of(longest);
      const double ux = (b.x_m - a.x_m) / len, uy = (b.y_m - a.y_m) / len;
      at.x_m = 0.5 * (a.x_m + b.x_m) - kEdgeInsetThreePoint_m * uy;
      at.y_m = 0.5 * (a.y_m + b.y_m) + kEdgeInsetThreePoint_m * ux;
      at.heading_rad = std::atan2(uy, ux);
      return at;
    }
    // Where no pass has a lane on the piece, anywhere the machine fits: next to a corner of it.
    const coverage::Region centres{piece_centres};
    const coverage::Point2 somewhere =
        NearestAdmissible(centres, piece_centres.outer.points.front());
    at.x_m = somewhere.x_m;
    at.y_m = somewhere.y_m;
    for (const auto& p : plan.coverage.passes)
      for (const coverage::Lane& lane : p.lanes)
        if (admissible.size() == 1 || WithinRegion(centres, lane.start, kStrayTolerance_m)) {
          at.x_m = lane.start.x_m;
          at.y_m = lane.start.y_m;
          at.heading_rad = lane.heading_rad();
          return at;
        }
    return at;
  };
  // Start: the entry pose, or set down on the first piece.
  dynamics::State start;
  if (site.entry) {
    start.x_m = site.entry->x_m;
    start.y_m = site.entry->y_m;
    start.heading_rad = site.entry->heading_rad;
  } else {
    start = set_down_on(headland_piece, inner);
  }
  plan.start = start;
  Executor ex(machine, start, options.step_s);
  auto inside = [&](const dynamics::State& q) {
    return coverage::Contains(admissible, {q.x_m, q.y_m});
  };
  if (!options.rotation_in_place) ex.ForbidTurnsInPlace(inside);
  // Every move is kept only if its simulated samples stay on the admissible centres: a leg
  // aimed along a clear line but driven with a heading error, or a short move that ends before
  // a turn's slip has died out, is caught where it happens, and the caller tries another way or
  // leaves that part out (and says so). The planned clearance is then kept by construction.
  ex.Confine([&](const dynamics::State& q) {
    return WithinRegion(admissible, {q.x_m, q.y_m}, kStrayTolerance_m);
  });
  // The executor keeps the samples of what it lays: the mop-up verifies them, and they are the
  // plan's trajectory.
  ex.RecordSamples(options.sample_period_s);

  // A route is driven as rest-to-rest moves, and each waypoint costs a stop and a start that
  // the route's stop-turn-go model (constant speed and yaw rate) does not see: round a column's
  // many-sided admissible hole the shortest route has a waypoint at every vertex. Before it is
  // driven, two waypoints b, c between a and d give way to one, q, where the lines a→b and d→c
  // meet, if a→q and q→d stay admissible and the rest-to-rest moves (closed form, as the
  // Executor drives them) take less time. The headings leaving a and arriving at d are kept, so
  // the turns there are unchanged.
  const double surge_tau_s =
      dynamics::TimeConstantsOf(machine, *dynamics::Allocate(machine, v_max, 0.0, nullptr)).surge_s;
  const double yaw_max = dynamics::MaxYawRate(machine);
  const double yaw_tau_s =
      dynamics::TimeConstantsOf(machine, *dynamics::Allocate(machine, 0.0, yaw_max, nullptr)).yaw_s;
  auto rest_to_rest = [](double amount, double w, double tau_s) {
    if (!(amount > 1e-9)) return 0.0;
    const double t1 = BangBangSwitchTime(amount, w, tau_s);
    return t1 + BangBangBrakeTime(t1, tau_s);
  };
  auto leg_s = [&](coverage::Point2 a, coverage::Point2 b) {
    return rest_to_rest(std::hypot(b.x_m - a.x_m, b.y_m - a.y_m), v_max, surge_tau_s);
  };
  auto turn_s = [&](coverage::Point2 a, coverage::Point2 b, coverage::Point2 c) {
    const double in = std::atan2(b.y_m - a.y_m, b.x_m - a.x_m);
    const double out = std::atan2(c.y_m - b.y_m, c.x_m - b.x_m);
    return rest_to_rest(std::fabs(WrapAngle(out - in)), yaw_max, yaw_tau_s);
  };
  auto fewer_stops = [&](std::vector<coverage::Point2> w) {
    for (bool merged = true; merged;) {
      merged = false;
      for (size_t i = 1; i + 2 < w.size(); ++i) {
        const coverage::Point2 a = w[i - 1], b = w[i], c = w[i + 1], d = w[i + 2];
        // q = b + s·(b − a) = c + r·(c − d), s, r ≥ 0.
        const double ux = b.x_m - a.x_m, uy = b.y_m - a.y_m;
        const double vx = c.x_m - d.x_m, vy = c.y_m - d.y_m;
        const double det = ux * (-vy) - uy * (-vx);
        if (std::fabs(det) < 1e-12) continue;
        const double ex_ = c.x_m - b.x_m, ey_ = c.y_m - b.y_m;
        const double s_ = (ex_ * (-vy) - ey_ * (-vx)) / det;
        const double r_ = (ux * ey_ - uy * ex_) / det;
        if (s_ < 0.0 || r_ < 0.0) continue;
        const coverage::Point2 q{b.x_m + s_ * ux, b.y_m + s_ * uy};
        const double before_s =
            leg_s(a, b) + turn_s(a, b, c) + leg_s(b, c) + turn_s(b, c, d) + leg_s(c, d);
        const double after_s = leg_s(a, q) + turn_s(a, q, d) + leg_s(q, d);
        if (after_s < before_s - 1e-6 && StraightIsClear(a, q, admissible) &&
            StraightIsClear(q, d, admissible)) {
          w[i] = q;
          w.erase(w.begin() + static_cast<long>(i) + 1);
          merged = true;
        }
      }
    }
    return w;
  };
  // A route's leg, driven and judged on its simulated samples (Executor::Confine). A leg that
  // strays off the admissible centres (a heading error, from a turn begun while the machine was
  // still moving, grows along it) is laid again as two halves, the machine stopping and aiming
  // anew half way, up to `splits` times.
  std::function<void(coverage::Point2, double, SegmentRole, int, int)> leg = [&](coverage::Point2
                                                                                     to,
                                                                                 double speed,
                                                                                 SegmentRole role,
                                                                                 int pass,
                                                                                 int splits) {
    const Executor::Mark before = ex.mark();
    const coverage::Point2 from{ex.state().x_m, ex.state().y_m};
    try {
      ex.MoveTo({to.x_m, to.y_m}, speed, role, pass);
    } catch (const NoTurnHere&) {
      if (splits == 0 || std::hypot(to.x_m - from.x_m, to.y_m - from.y_m) < 0.5) throw;
      ex.Rollback(before);
      leg({0.5 * (from.x_m + to.x_m), 0.5 * (from.y_m + to.y_m)}, speed, role, pass, splits - 1);
      leg(to, speed, role, pass, splits - 1);
    }
  };
  auto follow = [&](const Route& route, SegmentRole role, int pass, double speed) {
    std::vector<coverage::Point2> w;
    w.push_back({ex.state().x_m, ex.state().y_m});
    for (size_t i = 1; i < route.waypoints.size(); ++i)
      w.push_back({route.waypoints[i].x_m, route.waypoints[i].y_m});
    w = fewer_stops(std::move(w));
    for (size_t i = 1; i < w.size(); ++i) leg(w[i], speed, role, pass, kLegSplits);
  };

  const int pass_count = static_cast<int>(plan.coverage.passes.size());
  // For each pass, why it may fall short of options.min_coverage, where the planner knows
  // (empty: it does not), and the issue already saying the pass has no lanes, if any; the
  // shortfall itself is judged once, at the end, on the plan's own trajectory.
  std::vector<std::string> short_why(pass_count);
  std::vector<int> not_planned_issue(pass_count, -1);
  // An empty raster of the piece's reachable region, copied for each pass verified as it is
  // driven.
  const size_t piece_count = pieces.size();
  coverage::TrajectoryCoverage blank(plan.coverage.region.reachable, footprint);
  // Progress through the piece's pass k, `done` of the way.
  auto pass_progress = [&](size_t piece_index, int k, double done) {
    return 0.2 + 0.6 * (static_cast<double>(piece_index) + (k + done) / pass_count) /
                     static_cast<double>(piece_count);
  };
  for (size_t piece_index = 0; piece_index < piece_count; ++piece_index) {
    if (piece_index > 0) {
      piece = pieces[piece_index];
      headland_piece = admissible[piece];
      inner = headland_of(headland_piece);
      const dynamics::State to = set_down_on(headland_piece, inner);
      const Executor::Mark before_lift = ex.mark();
      try {
        ex.Lift(to, kLift_s, 0);
        ++plan.metrics.lift_count;
      } catch (const NoTurnHere& e) {
        ex.Rollback(before_lift);
        char where[120];
        std::snprintf(where, sizeof where,
                      "the piece of the slab about (%.1f, %.1f) is left out: ", to.x_m, to.y_m);
        for (int k = 0; k < pass_count; ++k)
          plan.issues.push_back({k, -1, where + std::string(e.what())});
        continue;
      }
    }
    if (piece_count > 1)
      blank = coverage::TrajectoryCoverage(
          coverage::ReachableFrom({headland_piece}, plan.coverage.region.reachable, footprint),
          footprint);
    for (int k = 0; k < pass_count; ++k) {
      const coverage::PassPlan& pass = plan.coverage.passes[k];
      report(pass_progress(piece_index, k, 0.0),
             "pass " + std::to_string(k + 1) + " of " + std::to_string(pass_count));
      const TourPose here{ex.state().x_m, ex.state().y_m, ex.state().heading_rad};
      // Lanes of two cells join a strip if the turn between them, at either end, is no worse than
      // twice the straight stop-turn-go move: round a column, not round a wall.
      auto joinable = [&](const Lane& a, const Lane& b) {
        auto turn = [&](coverage::Point2 from, double from_heading, coverage::Point2 to,
                        double to_heading) {
          poll();
          const double t =
              times.Time({from.x_m, from.y_m, from_heading}, {to.x_m, to.y_m, to_heading}, true);
          return t <= 2.0 * StopTurnGoTime({from, to}, from_heading, to_heading, true, ro);
        };
        const double h = a.heading_rad();
        return turn(a.end, h, b.end, h + dynamics::kPi) &&
               turn(a.start, h + dynamics::kPi, b.start, h);
      };
      // The strips of a pass's lanes (cells' lanes in coverage's order), each with its four ways;
      // strips the machine cannot reach become issues.
      struct Strips {
        std::vector<int> cell_ids;
        std::vector<std::vector<CellWay>> ways;
        std::vector<CellWays> tour_ways;
        std::vector<PlanIssue> issues;
      };
      auto strips_of = [&](const coverage::PassPlan& lanes_of,
                           const coverage::Region& link_region) {
        Strips st;
        // Lanes grouped by cell, in coverage's order inside a cell.
        std::vector<std::vector<Lane>> by_cell(lanes_of.decomposition.cells.size());
        for (const Lane& l : lanes_of.lanes)
          if (l.cell >= 0 && l.cell < static_cast<int>(by_cell.size()))
            by_cell[l.cell].push_back(l);
        std::vector<Lane> pass_lanes;
        for (const auto& cell_lanes : by_cell)
          pass_lanes.insert(pass_lanes.end(), cell_lanes.begin(), cell_lanes.end());
        for (const std::vector<Lane>& strip :
             SplitIntoStrips(pass_lanes, lanes_of.sweep_angle_rad, lane_spacing, joinable)) {
          const int c = strip.front().cell;
          // A strip on another piece of the admissible centres is driven when the machine is
          // there.
          if (piece_count > 1 &&
              !WithinRegion({headland_piece}, strip.front().start, kStrayTolerance_m))
            continue;
          auto cell_ways = WaysOf(strip, link_region);
          const coverage::Pose2 from{here.x_m, here.y_m, here.heading_rad};
          const coverage::Pose2 to{cell_ways[0].lanes.front().start.x_m,
                                   cell_ways[0].lanes.front().start.y_m, 0.0};
          // The cheap query first; the full one only to say why a cell cannot be reached.
          const Route probe =
              times.Time(from, to, false) == kInf ? router.Plan(from, to, false) : Route{};
          if (!probe.message.empty() && !probe.found) {
            // Once per cell, naming the first of its strips that cannot be reached.
            const bool said = std::any_of(st.issues.begin(), st.issues.end(),
                                          [&](const PlanIssue& issue) { return issue.cell == c; });
            if (!said)
              st.issues.push_back(
                  {k, c,
                   CellName(k, c) +
                       " cannot be reached from the machine's position: " + probe.message});
            continue;
          }
          CellWays tw;
          for (const CellWay& w : cell_ways) {
            tw.entry.push_back(EntryOf(w));
            tw.exit.push_back(ExitOf(w));
          }
          st.cell_ids.push_back(c);
          st.ways.push_back(std::move(cell_ways));
          st.tour_ways.push_back(std::move(tw));
        }
        return st;
      };
      const Strips strips = strips_of(pass, admissible);
      plan.issues.insert(plan.issues.end(), strips.issues.begin(), strips.issues.end());
      const std::vector<std::vector<CellWay>>& ways = strips.ways;
      const std::vector<CellWays>& tour_ways = strips.tour_ways;
      std::optional<TourPose> finish;
      if (k + 1 == pass_count && site.exit)
        finish = TourPose{site.exit->x_m, site.exit->y_m, site.exit_heading_rad.value_or(0.0)};
      const dynamics::State pass_start = ex.state();
      // The pass's samples are those the executor records after the one it has now.
      const size_t pass_first_sample = ex.samples().size();

      // Patches of the reachable region the pass so far leaves unfinished, as the admissible
      // centres nearest to them (where a full turn in place finishes them).
      // The pass's coverage so far, extended with the samples laid since the last look (and
      // started again, from `blank`, whenever the pass is).
      coverage::TrajectoryCoverage pass_coverage = blank;
      size_t fed = pass_first_sample;
      auto start_over = [&](const Executor& at) {
        ex = at;
        pass_coverage = blank;
        fed = pass_first_sample;
      };
      auto patches_left = [&](double* ratio,
                              std::vector<coverage::PolygonWithHoles>* polygons = nullptr) {
        poll();
        std::vector<coverage::TimedPose> poses;
        if (fed == pass_first_sample)
          poses.push_back({0.0, pass_start.x_m, pass_start.y_m, pass_start.heading_rad, k});
        for (; fed < ex.samples().size(); ++fed) {
          const dynamics::State& s = ex.samples()[fed].state;
          poses.push_back({ex.samples()[fed].t_s, s.x_m, s.y_m, s.heading_rad, k});
        }
        pass_coverage.Extend(poses);
        poll();
        const coverage::CoverageReport pass_cover = pass_coverage.Report();
        poll();
        std::vector<coverage::Point2> targets;
        const double smallest =
            pass_cover.coverage_ratio < kMopUpTargetRatio ? kMopUpNoise_m2 : kMopUpPatch_m2;
        for (const coverage::PolygonWithHoles& patch : pass_cover.uncovered) {
          const double area = coverage::Area(patch);
          if (area < smallest) continue;
          if (polygons) polygons->push_back(patch);
          coverage::Point2 centre{0, 0};
          for (const auto& q : patch.outer.points)
            centre = {centre.x_m + q.x_m, centre.y_m + q.y_m};
          const double n = static_cast<double>(patch.outer.points.size());
          targets.push_back(NearestAdmissible(admissible, {centre.x_m / n, centre.y_m / n}));
          // A patch larger than a full turn finishes (a bay no lane of the pass runs into) gets
          // a target every reach across it too, each at the admissible centre nearest to it.
          if (area > kMopUpOneTurn_m2) {
            double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
            for (const auto& q : patch.outer.points) {
              x0 = std::min(x0, q.x_m), x1 = std::max(x1, q.x_m);
              y0 = std::min(y0, q.y_m), y1 = std::max(y1, q.y_m);
            }
            const double step = footprint.reach_m();
            for (double x = x0 + 0.5 * step; x < x1; x += step)
              for (double y = y0 + 0.5 * step; y < y1; y += step)
                if (coverage::Contains(coverage::Region{patch}, {x, y}))
                  targets.push_back(NearestAdmissible(admissible, {x, y}));
          }
        }
        *ratio = pass_cover.coverage_ratio;
        return targets;
      };

      // Drives the pass: its strips, and a full turn in place at each of `spins`, all in the order
      // OrderCells finds from the machine's position. Issues and counts go to the plan only for
      // the drive that is kept.
      struct Drive {
        std::vector<PlanIssue> issues;
        int lanes = 0, turns = 0;
      };
      // A stop of the pass: a strip run one of its ways (order, way as in Tour), or a full turn in
      // place at spin_at[way] (order −1).
      std::vector<coverage::Point2> spin_at;
      // With `uturns`, consecutive lanes are joined by a U-turn at speed wherever it stays on
      // admissible centres (Executor::UTurn; the headland layout below leaves room for it), by a
      // turn in place elsewhere.
      auto drive = [&](const Tour& tour, const Strips& st, bool uturns) {
        // One stop of the tour: a strip run one of its ways, or a full turn at a patch.
        auto drive_stop = [&](size_t i, Drive& d) {
          report(pass_progress(piece_index, k, 0.9 * i / tour.order.size()),
                 "pass " + std::to_string(k + 1) + " of " + std::to_string(pass_count));
          if (tour.order[i] < 0) {
            const coverage::Point2 target = spin_at[tour.way[i]];
            const Route to = router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                                         {target.x_m, target.y_m, 0.0}, false);
            if (!to.found) return;
            follow(to, SegmentRole::kTransit, k, v_max);
            ex.RotateBy(2.0 * dynamics::kPi, SegmentRole::kTurn, k);
            return;
          }
          const CellWay& way = st.ways[tour.order[i]][tour.way[i]];
          const int cell = st.cell_ids[tour.order[i]];
          const Lane& first = way.lanes.front();
          const Route in =
              router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                          {first.start.x_m, first.start.y_m, first.heading_rad()}, true);
          if (!in.found) {
            d.issues.push_back(
                {k, cell, CellName(k, cell) + ": no route to its first lane: " + in.message});
            return;
          }
          follow(in, SegmentRole::kTransit, k, v_max);
          bool moving = false;  // entering lane j at speed, out of a U-turn
          for (size_t j = 0; j < way.lanes.size(); ++j) {
            const Lane& lane = way.lanes[j];
            poll();
            // What is left of the lane, along it from where the machine is.
            const double h = lane.heading_rad(), c = std::cos(h), sn = std::sin(h);
            const double left_m = uturns ? std::max(0.0, (lane.end.x_m - ex.state().x_m) * c +
                                                             (lane.end.y_m - ex.state().y_m) * sn)
                                         : lane.length_m();
            ++d.lanes;
            if (uturns && j + 1 < way.lanes.size()) {
              const Lane& next = way.lanes[j + 1];
              // Run on to whichever lane end reaches further, brake for the U-turn's first phase
              // and turn; or, if that does not work out, stop at the lane end and turn in place.
              const double further_m = std::max(
                  0.0, (next.start.x_m - lane.end.x_m) * c + (next.start.y_m - lane.end.y_m) * sn);
              const Executor::Mark before_lane = ex.mark();
              if (!moving) ex.RotateTo(h, j == 0 ? SegmentRole::kTransit : SegmentRole::kTurn, k);
              const double brake_m = ex.UTurnBrakeDistance(lane_speed);
              if (left_m + further_m > brake_m + kUTurnEarly_m + 1.0) {
                ex.Cruise(left_m + further_m - brake_m - kUTurnEarly_m, h, lane_speed,
                          SegmentRole::kLane, k);
                if (ex.UTurn({next.start.x_m, next.start.y_m}, next.heading_rad(), lane_speed,
                             inside, SegmentRole::kTurn, k)) {
                  ++d.turns;
                  moving = true;
                  continue;
                }
              }
              ex.Rollback(before_lane);
            }
            if (moving) {
              ex.CruiseToStop(left_m, h, lane_speed, SegmentRole::kLane, k);
            } else {
              ex.RotateTo(h, j == 0 ? SegmentRole::kTransit : SegmentRole::kTurn, k);
              ex.Advance(left_m, lane_speed, SegmentRole::kLane, k);
            }
            moving = false;
            if (j + 1 == way.lanes.size()) break;
            ++d.turns;
            const Lane& next = way.lanes[j + 1];
            if (way.link_after[j]) {
              ex.MoveTo({next.start.x_m, next.start.y_m}, lane_speed, SegmentRole::kTurn, k);
            } else {
              const Route turn =
                  router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                              {next.start.x_m, next.start.y_m, next.heading_rad()}, true);
              if (!turn.found) {
                d.issues.push_back({k, cell,
                                    CellName(k, cell) + ": no way from lane " + std::to_string(j) +
                                        " to the next: " + turn.message});
                break;
              }
              follow(turn, SegmentRole::kTurn, k, lane_speed);
            }
          }
        };
        Drive d;
        for (size_t i = 0; i < tour.order.size(); ++i) {
          // A stop with no room for a turn it needs (without turns in place: a bay too small
          // for a three-point turn) is left out, and said; it never cancels the pass.
          const Executor::Mark at_stop = ex.mark();
          const Drive before_stop = d;
          try {
            drive_stop(i, d);
          } catch (const NoTurnHere& e) {
            ex.Rollback(at_stop);
            d = before_stop;
            const int cell = tour.order[i] < 0 ? -1 : st.cell_ids[tour.order[i]];
            d.issues.push_back(
                {k, cell,
                 (cell < 0 ? "pass " + std::to_string(k) + " patch" : CellName(k, cell)) +
                     " is left out: " + e.what()});
          }
        }
        return d;
      };

      // Mop-up: the machine goes to each patch still left, nearest first, for a full turn in place
      // at the nearest admissible centre; at most two rounds. Returns the pass's coverage ratio.
      // `known`, if given, are the patches as the pass stands (with its ratio), already measured.
      auto mop_up = [&](const std::vector<coverage::Point2>* known = nullptr,
                        double known_ratio = 0.0) {
        double ratio = known_ratio;
        for (int round = 0;; ++round) {
          std::vector<coverage::Point2> targets =
              round == 0 && known ? *known : patches_left(&ratio);
          if (targets.empty() || round == 2) break;
          std::vector<coverage::Point2> visited;
          while (!targets.empty()) {
            // Greedy: nearest patch first; a full turn finishes everything within the reach.
            size_t best = 0;
            for (size_t t = 1; t < targets.size(); ++t)
              if (std::hypot(targets[t].x_m - ex.state().x_m, targets[t].y_m - ex.state().y_m) <
                  std::hypot(targets[best].x_m - ex.state().x_m,
                             targets[best].y_m - ex.state().y_m))
                best = t;
            poll();
            const coverage::Point2 target = targets[best];
            targets.erase(targets.begin() + static_cast<long>(best));
            bool near_visited = false;
            for (const auto& v : visited)
              near_visited |=
                  std::hypot(v.x_m - target.x_m, v.y_m - target.y_m) < 0.5 * footprint.reach_m();
            if (near_visited) continue;
            const Route to = router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                                         {target.x_m, target.y_m, 0.0}, false);
            if (!to.found) continue;
            const Executor::Mark before_spin = ex.mark();
            try {
              follow(to, SegmentRole::kTransit, k, v_max);
              ex.RotateBy(2.0 * dynamics::kPi, SegmentRole::kTurn, k);
            } catch (const NoTurnHere&) {
              ex.Rollback(before_spin);  // no room to turn there without turning in place
              continue;
            }
            visited.push_back(target);
          }
        }
        return ratio;
      };

      // Without turns in place, what the mop-up's full turns leave (a full turn is a series of
      // three-point turns, which a bay's corner, a neck or a taper has no room for) is finished by
      // stabs: the machine drives straight into the patch, as far as the admissible centres allow,
      // along a heading that sweeps the discs over it, and backs out the same way, with no turn
      // there. The patches are sampled on a grid; from the machine, the nearest sample left is
      // taken, and the stabs that would sweep it are scored on the samples they sweep (the
      // straight swath: each disc's centre L to the side of the machine's line, within R2 of it):
      // the best few are tried, each kept if it is driven on the admissible centres (a route to
      // its start, a turn there onto its line, the stab and the way back), else taken back. What
      // no stab sweeps is left. Returns the pass's coverage ratio.
      auto stab_up = [&](double known_ratio) {
        double ratio = known_ratio;
        const double r2 = footprint.disc_radius_m - kStabSweepMargin_m;
        const double half = footprint.half_spacing_m;
        struct Stab {
          coverage::Point2 from, to;  // the stab's start (where it backs out to) and its end
          int score = 0;
          double distance_m = 0.0;  // from the machine to the start, straight
          double length_m = 0.0;
        };
        // Whether a stab sweeps p.
        auto sweeps = [&](const Stab& st, coverage::Point2 p) {
          const double len = std::hypot(st.to.x_m - st.from.x_m, st.to.y_m - st.from.y_m);
          const double nx = -(st.to.y_m - st.from.y_m) / len, ny = (st.to.x_m - st.from.x_m) / len;
          for (const double side : {-half, half}) {
            const coverage::Point2 a{st.from.x_m + side * nx, st.from.y_m + side * ny};
            const coverage::Point2 b{st.to.x_m + side * nx, st.to.y_m + side * ny};
            if (coverage::DistanceToSegment(p, a, b) <= r2) return true;
          }
          return false;
        };
        // Where the machine backs out to must leave it clear of the admissible centres' edge, to
        // be routed on from.
        auto roomy = [&](coverage::Point2 p) {
          for (int i = 0; i < 8; ++i) {
            const double a = 0.25 * dynamics::kPi * i;
            if (!coverage::Contains(admissible, {p.x_m + kStabRoom_m * std::cos(a),
                                                 p.y_m + kStabRoom_m * std::sin(a)}))
              return false;
          }
          return true;
        };
        // The marks before each stab kept: the last ones are taken back if the machine cannot
        // turn where they leave it (every later move would fail from there).
        std::vector<Executor::Mark> kept_stabs;
        const dynamics::State stabs_start = ex.state();
        for (int round = 0; round < kStabRounds; ++round) {
          std::vector<coverage::PolygonWithHoles> patches;
          patches_left(&ratio, &patches);
          if (patches.empty() || ratio >= kMopUpTargetRatio) break;
          std::vector<coverage::Point2> spots;
          for (const coverage::PolygonWithHoles& patch : patches) {
            double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
            coverage::Point2 centre{0, 0};
            for (const auto& q : patch.outer.points) {
              x0 = std::min(x0, q.x_m), x1 = std::max(x1, q.x_m);
              y0 = std::min(y0, q.y_m), y1 = std::max(y1, q.y_m);
              centre = {centre.x_m + q.x_m, centre.y_m + q.y_m};
            }
            const size_t before = spots.size();
            for (double x = std::floor(x0 / kStabGrid_m) * kStabGrid_m; x < x1; x += kStabGrid_m)
              for (double y = std::floor(y0 / kStabGrid_m) * kStabGrid_m; y < y1; y += kStabGrid_m)
                if (coverage::Contains(patch, {x, y})) spots.push_back({x, y});
            const double n = static_cast<double>(patch.outer.points.size());
            if (spots.size() == before && n > 0) spots.push_back({centre.x_m / n, centre.y_m / n});
          }
          // Only what the piece of the admissible centres the machine is on can reach (the
          // slab's other pieces are said to be left out).
          {
            std::vector<coverage::Point2> reachable;
            for (const coverage::Point2& p : spots)
              if (DistanceTo(headland_piece, p) <= footprint.reach_m()) reachable.push_back(p);
            spots = std::move(reachable);
          }
          int tries = 0;
          // The stabs tried this round that could not be driven: one along nearly the same line
          // would not be either, and is not tried.
          std::vector<Stab> failed;
          auto like_failed = [&](const Stab& st) {
            for (const Stab& f : failed)
              if (std::hypot(f.to.x_m - st.to.x_m, f.to.y_m - st.to.y_m) < kStabLike_m &&
                  std::hypot(f.from.x_m - st.from.x_m, f.from.y_m - st.from.y_m) < kStabLike_m)
                return true;
            return false;
          };
          while (!spots.empty() && tries < kStabTries) {
            poll();
            size_t nearest = 0;
            auto away = [&](coverage::Point2 p) {
              return std::hypot(p.x_m - ex.state().x_m, p.y_m - ex.state().y_m);
            };
            for (size_t i = 1; i < spots.size(); ++i)
              if (away(spots[i]) < away(spots[nearest])) nearest = i;
            const coverage::Point2 q = spots[nearest];
            // The stabs' ends: the admissible centres nearest q and nearest the samples about it.
            std::vector<coverage::Point2> ends{NearestAdmissible(admissible, q)};
            for (size_t i = 0, taken = 0; i < spots.size() && taken < kStabEnds; ++i) {
              if (std::hypot(spots[i].x_m - q.x_m, spots[i].y_m - q.y_m) > footprint.reach_m())
                continue;
              const coverage::Point2 e = NearestAdmissible(admissible, spots[i]);
              bool near_one = false;
              for (const auto& o : ends)
                near_one |= std::hypot(o.x_m - e.x_m, o.y_m - e.y_m) < kStabEndSpacing_m;
              if (near_one) continue;
              ends.push_back(e);
              ++taken;
            }
            // The samples a stab of q could sweep.
            std::vector<coverage::Point2> about_q;
            for (const coverage::Point2& p : spots)
              if (std::hypot(p.x_m - q.x_m, p.y_m - q.y_m) <=
                  kStabAlongEdge_m + 2.0 * footprint.reach_m())
                about_q.push_back(p);
            std::vector<Stab> stabs;
            for (const coverage::Point2& e : ends) {
              // Every kStabHeadings-th of a turn, and both ways along the admissible centres'
              // edge nearest the end (a sliver along a slanted edge is swept along it).
              // The edge's stabs run kStabEdgeInset_m inside it and may be longer, up to
              // kStabAlongEdge_m: they drive the edge again.
              struct Heading {
                double rad;
                bool along_edge;
              };
              std::vector<Heading> headings;
              for (int h = 0; h < kStabHeadings; ++h)
                headings.push_back({2.0 * dynamics::kPi * h / kStabHeadings, false});
              const double along = NearestEdgeBearing(admissible, e);
              headings.push_back({along, true});
              headings.push_back({along + dynamics::kPi, true});
              for (const Heading& heading : headings) {
                const double a = heading.rad;
                const double ux = std::cos(a), uy = std::sin(a);
                coverage::Point2 end = e;
                if (heading.along_edge) {
                  const coverage::Point2 left{e.x_m - kStabEdgeInset_m * uy,
                                              e.y_m + kStabEdgeInset_m * ux};
                  const coverage::Point2 right{e.x_m + kStabEdgeInset_m * uy,
                                               e.y_m - kStabEdgeInset_m * ux};
                  end = coverage::Contains(admissible, left) ? left : right;
                }
                const double longest = heading.along_edge ? kStabAlongEdge_m : kStabLongest_m;
                // The end pulled back a little along the line, and the start as far back as
                // the admissible centres stay clear (sampled: the executor judges the drive).
                const coverage::Point2 to{end.x_m - kStabPullBack_m * ux,
                                          end.y_m - kStabPullBack_m * uy};
                if (!coverage::Contains(admissible, to)) continue;
                // (A shorter stab sweeps part of what a longer one on its line does: if the
                // longest does not sweep q, none does.)
                if (!sweeps({{to.x_m - longest * ux, to.y_m - longest * uy}, to}, q)) continue;
                double clear = 0.0;
                while (clear < longest + kStabStep_m &&
                       coverage::Contains(admissible, {to.x_m - (clear + kStabStep_m) * ux,
                                                       to.y_m - (clear + kStabStep_m) * uy}))
                  clear += kStabStep_m;
                // A short stab, and where the line runs on clear, a long one that starts in
                // the open, out of a bay or a neck, where the turn onto the line finds room.
                const double full = std::min(longest, clear - kStabStep_m);
                const double short_m = heading.along_edge ? full : std::min(kStabLength_m, full);
                for (const double length : {short_m, full}) {
                  if (length < kStabShortest_m ||
                      (length == full && full < short_m + 1.0 && short_m != full))
                    continue;
                  Stab st{{to.x_m - length * ux, to.y_m - length * uy}, to, 0, 0.0, length};
                  if (!roomy(st.from) || !sweeps(st, q) || like_failed(st)) continue;
                  for (const auto& p : about_q) st.score += sweeps(st, p) ? 1 : 0;
                  if (st.score < kStabLeast) continue;
                  st.distance_m = away(st.from);
                  stabs.push_back(st);
                  if (short_m == full) break;
                }
              }
            }
            std::stable_sort(stabs.begin(), stabs.end(), [](const Stab& a, const Stab& b) {
              // Of those that sweep as much, the shorter stab, then the nearer.
              if (a.score != b.score) return a.score > b.score;
              if (a.length_m != b.length_m) return a.length_m < b.length_m;
              return a.distance_m < b.distance_m;
            });
            const Stab* kept = nullptr;
            for (size_t c = 0; c < stabs.size() && c < kStabCandidates && !kept; ++c) {
              ++tries;
              const Stab& st = stabs[c];
              const Route to = router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                                           {st.from.x_m, st.from.y_m, 0.0}, false);
              if (!to.found) {
                failed.push_back(st);
                continue;
              }
              const Executor::Mark before_stab = ex.mark();
              try {
                follow(to, SegmentRole::kTransit, k, v_max);
                ex.MoveTo({st.to.x_m, st.to.y_m}, lane_speed, SegmentRole::kTurn, k);
                ex.MoveTo({st.from.x_m, st.from.y_m}, v_max, SegmentRole::kTurn, k);
                if (!roomy({ex.state().x_m, ex.state().y_m}))
                  throw NoTurnHere("the stab ends on the admissible centres' edge");
                kept_stabs.push_back(before_stab);
                kept = &st;
              } catch (const NoTurnHere&) {
                ex.Rollback(before_stab);
                failed.push_back(st);
              }
            }
            // The samples the stab kept sweeps are done; without one, q is left (with what the
            // best stab would have swept: no other sweeps much of it).
            const Stab* done = kept ? kept : (stabs.empty() ? nullptr : &stabs.front());
            std::vector<coverage::Point2> left;
            for (size_t i = 0; i < spots.size(); ++i)
              if (i != nearest && !(done && sweeps(*done, spots[i]))) left.push_back(spots[i]);
            spots = std::move(left);
          }
        }
        if (!kept_stabs.empty()) {
          bool taken_back = false;
          for (size_t back = 0; back < kStuckBacktrack && !kept_stabs.empty() && !CanTurn(ex, k);
               ++back) {
            ex.Rollback(kept_stabs.back());
            kept_stabs.pop_back();
            taken_back = true;
          }
          if (taken_back) {  // measured again from the pass's start: the raster cannot forget
            pass_coverage = blank;
            fed = pass_first_sample;
            patches_left(&ratio);
          }
        }
        // The stabs end wherever the last patch was, a taper's tip perhaps, where the next pass
        // would begin with no room for its edging run: before another pass the machine goes back
        // to where they began, facing as it did there, or as near that as it can.
        if (!kept_stabs.empty() && k + 1 < pass_count) {
          // The turn onto that heading is made there, or, where it has no room, on the line a
          // little behind or ahead, the machine then driving straight onto the spot; else it
          // arrives however the route brings it.
          const Executor::Mark stabbed = ex.mark();
          const double ux = std::cos(stabs_start.heading_rad),
                       uy = std::sin(stabs_start.heading_rad);
          bool back_there = false;
          for (const double off_m : kStabReturnTurnAt_m) {
            const coverage::Point2 turn_at{stabs_start.x_m + off_m * ux,
                                           stabs_start.y_m + off_m * uy};
            if (!coverage::Contains(admissible, turn_at)) continue;
            const Route back = router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                                           {turn_at.x_m, turn_at.y_m, 0.0}, false);
            if (!back.found) continue;
            try {
              follow(back, SegmentRole::kTransit, k, v_max);
              ex.RotateTo(stabs_start.heading_rad, SegmentRole::kTransit, k);
              const double c = std::cos(ex.state().heading_rad),
                           sn = std::sin(ex.state().heading_rad);
              const double along =
                  (stabs_start.x_m - ex.state().x_m) * c + (stabs_start.y_m - ex.state().y_m) * sn;
              if (along > 0.0)
                ex.Advance(along, v_max, SegmentRole::kTransit, k);
              else
                ex.Back(-along, SegmentRole::kTransit, k);
              back_there = true;
              break;
            } catch (const NoTurnHere&) {
              ex.Rollback(stabbed);
            }
          }
          const Route back =
              back_there ? Route{}
                         : router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                                       {stabs_start.x_m, stabs_start.y_m, 0.0}, false);
          if (back.found) {
            try {
              follow(back, SegmentRole::kTransit, k, v_max);
            } catch (const NoTurnHere&) {
              ex.Rollback(stabbed);
            }
          }
        }
        return ratio;
      };

      // Lanes end with quarter turns, which finish a lane's end where it meets the slab edge
      // square on; where it meets it at a slant, or round a column, a little is left. The pass is
      // driven and verified, and the patches it leaves are finished in one of two ways, whichever
      // is faster of those that finish the pass: a mop-up after the pass, or the pass driven again
      // with a full turn in place at each patch ordered in among the strips (OrderCells), which
      // saves the trip back but may run strips other ways and so leave other patches, mopped up in
      // turn.
      const Executor before_pass = ex;
      Drive driven;
      double ratio = -1.0;  // nothing driven yet
      // The way of driving the pass just driven (ending where the executor is now), kept if it is
      // Better than the one kept so far, which ended at `other`; else back to that.
      auto keep_better = [&](Drive&& candidate, double candidate_ratio, const Executor& other) {
        if (Better(candidate_ratio, ex.time_s(), ratio, other.time_s())) {
          driven = std::move(candidate);
          ratio = candidate_ratio;
        } else {
          ex = other;
        }
      };
      // Without turns in place only the headland layout is planned: the standard layout's lanes end
      // on the boundary of the admissible centres, with no room for a three-point turn.
      if (options.rotation_in_place) {
        const Tour tour = OrderCells(here, finish, tour_ways, hop, hop_bound);
        driven = drive(tour, strips, false);
        ratio = 0.0;
        const std::vector<coverage::Point2> patches = patches_left(&ratio);
        ratio = mop_up(&patches, ratio);
        if (!patches.empty()) {
          const Executor after_mop_up = ex;
          std::vector<CellWays> stops = tour_ways;
          for (const coverage::Point2& p : patches) {
            bool near_another = false;
            for (const coverage::Point2& q : spin_at)
              near_another |= std::hypot(p.x_m - q.x_m, p.y_m - q.y_m) < 0.5 * footprint.reach_m();
            if (near_another || times.Time({here.x_m, here.y_m, here.heading_rad},
                                           {p.x_m, p.y_m, 0.0}, false) == kInf)
              continue;
            // Any heading will do: four ways, arriving and leaving square to the site frame.
            CellWays w;
            for (int q = 0; q < 4; ++q) {
              const TourPose pose{p.x_m, p.y_m, 0.5 * dynamics::kPi * q};
              w.entry.push_back(pose);
              w.exit.push_back(pose);
            }
            stops.push_back(std::move(w));
            spin_at.push_back(p);
          }
          Tour with_spins = OrderCells(here, finish, stops, hop, hop_bound);
          for (size_t i = 0; i < with_spins.order.size(); ++i)
            if (with_spins.order[i] >= static_cast<int>(ways.size())) {
              with_spins.way[i] = with_spins.order[i] - static_cast<int>(ways.size());
              with_spins.order[i] = -1;
            }
          start_over(before_pass);
          Drive again = drive(with_spins, strips, false);
          const double again_ratio = mop_up();
          keep_better(std::move(again), again_ratio, after_mop_up);
        }
      }

      // Why a pass without turns in place has no headland layout, for its issue.
      std::string no_headland =
          "without turns in place it needs the headland layout, and this pass has none (no lanes "
          "inside the edging run, or a strip that cannot be reached)";
      // Shuttling along a corridor: where the admissible centres are too narrow for a three-point
      // turn (at most 1.5 m across its longest edge) and the machine faces along it, the pass
      // drives two lines kEdgeInsetThreePoint_m inside its long sides from end to end, forward one
      // way and backing the other, and steps sideways (Executor::Sidestep) from one line to the
      // other.
      auto shuttle = [&]() {
        const std::optional<Corridor> corridor = CorridorOf(coverage::Region{headland_piece});
        if (!corridor) return false;
        const Corridor& c = *corridor;
        const double facing = WrapAngle(ex.state().heading_rad - std::atan2(c.uy, c.ux));
        if (!(std::fabs(facing) < 1e-3 || std::fabs(std::fabs(facing) - dynamics::kPi) < 1e-3))
          return false;
        const double dir = std::fabs(facing) < 0.5 * dynamics::kPi ? 1.0 : -1.0;
        auto s_of = [&](double x, double y) { return (x - c.o.x_m) * c.ux + (y - c.o.y_m) * c.uy; };
        auto t_of = [&](double x, double y) {
          return (x - c.o.x_m) * -c.uy + (y - c.o.y_m) * c.ux;
        };
        // The nearer side first.
        const double t0 = t_of(ex.state().x_m, ex.state().y_m);
        const bool high_first = std::fabs(c.sides[1].t - t0) < std::fabs(c.sides[0].t - t0);
        const Corridor::Side& first = c.sides[high_first ? 1 : 0];
        const Corridor::Side& second = c.sides[high_first ? 0 : 1];
        const double t_first = first.t, t_second = second.t;
        const double lo1 = first.lo, hi1 = first.hi, lo2 = second.lo, hi2 = second.hi;
        const double step_room = 1.6;  // a sidestep across the corridor runs about 1.4 m on
        auto here_s = [&]() { return s_of(ex.state().x_m, ex.state().y_m); };
        auto here_t = [&]() { return t_of(ex.state().x_m, ex.state().y_m); };
        // Straight along the line to s (ahead: forward, behind: backing up).
        auto drive_to = [&](double s_target, SegmentRole role) {
          const double ahead = dir * (s_target - here_s());
          if (ahead > 0)
            ex.Advance(ahead, lane_speed, role, k);
          else
            ex.Back(-ahead, role, k);
        };
        const double ahead_end1 = dir > 0 ? hi1 : lo1, behind_end1 = dir > 0 ? lo1 : hi1;
        const double ahead_end2 = dir > 0 ? hi2 : lo2, behind_end2 = dir > 0 ? lo2 : hi2;
        // Onto the first line, with room ahead for the sidestep.
        if (dir * (ahead_end1 - here_s()) < step_room)
          drive_to(ahead_end1 - dir * step_room, SegmentRole::kTransit);
        if (!ex.Sidestep(dir * (t_first - here_t()), inside, SegmentRole::kTransit, k))
          return false;
        drive_to(behind_end1, SegmentRole::kLane);
        drive_to(ahead_end1, SegmentRole::kLane);
        drive_to(ahead_end1 - dir * step_room, SegmentRole::kTurn);
        if (!ex.Sidestep(dir * (t_second - here_t()), inside, SegmentRole::kTurn, k)) return false;
        drive_to(ahead_end2, SegmentRole::kLane);
        drive_to(behind_end2, SegmentRole::kLane);
        return true;
      };

      // The headland layout, where the site has one:
      if (inner) {
        const Executor standard = ex;
        start_over(before_pass);
        const Strips inner_strips = strips_of(inner->passes[k], inner->region.admissible_centres);
        // The edging run's corners, kEdgeInset_m inside the admissible centres' ring (each edge
        // moved in by that much), or kEdgeInsetThreePoint_m without turns in place.
        const double edge_inset_m =
            options.rotation_in_place ? kEdgeInset_m : kEdgeInsetThreePoint_m;
        // (A hole's ring runs clockwise, so the admissible centres are on its left too.)
        auto inset = [&](const coverage::Ring& outline) {
          std::vector<coverage::Point2> out;
          const auto& r = outline.points;
          for (size_t i = 0; i < r.size(); ++i) {
            const coverage::Point2 a = r[(i + r.size() - 1) % r.size()], v = r[i],
                                   b = r[(i + 1) % r.size()];
            const std::optional<Corner> c = CornerAt(a, v, b);
            if (!c) continue;
            const coverage::Point2 n = c->bisector;
            const double along =
                edge_inset_m / std::max(0.2, n.x_m * c->normal_in.x_m + n.y_m * c->normal_in.y_m);
            const coverage::Point2 q{v.x_m + along * n.x_m, v.y_m + along * n.y_m};
            if (coverage::Contains(admissible, q)) out.push_back(q);
          }
          return out;
        };
        std::vector<coverage::Point2> ring = inset(headland_piece.outer);  // CCW
        // Drives round a ring from its point `from`, back to it, stopping at each corner and
        // turning there towards the next. Where that turn finds no room (without turns in place:
        // a three-point turn needs a little room to the side, and a bay may be too small for it),
        // the corner is approached again moved in along its bisector by kCornerPullIn_m steps, and
        // then the next corner is left out: the run goes on to the one after, straight where that
        // stays admissible, else by a route. What a moved or skipped corner leaves is for the
        // lanes and the mop-up, or is reported with the pass's coverage; it never cancels the run.
        auto edging_run = [&](const std::vector<coverage::Point2>& r, size_t from) {
          const size_t n = r.size();
          auto inward = [&](size_t j) {
            const std::optional<Corner> c = CornerAt(r[(j + n - 1) % n], r[j], r[(j + 1) % n]);
            return c ? c->bisector : coverage::Point2{0.0, 0.0};
          };
          // Turns towards q where the machine is and drives there (NoTurnHere if the turn has no
          // room); false if q cannot be reached at all.
          auto go = [&](coverage::Point2 q) {
            const coverage::Point2 at{ex.state().x_m, ex.state().y_m};
            const double dx = q.x_m - at.x_m, dy = q.y_m - at.y_m;
            if (std::hypot(dx, dy) < 1e-6) return true;
            if (StraightIsClear(at, q, admissible)) {
              ex.RotateTo(std::atan2(dy, dx), SegmentRole::kTurn, k);
              // Measured again: a three-point turn ends within millimetres of where it began.
              const double ax = q.x_m - ex.state().x_m, ay = q.y_m - ex.state().y_m;
              ex.Advance(std::max(0.0, ax * std::cos(ex.state().heading_rad) +
                                           ay * std::sin(ex.state().heading_rad)),
                         lane_speed, SegmentRole::kLane, k);
              return true;
            }
            const Route around =
                router.Plan({at.x_m, at.y_m, ex.state().heading_rad}, {q.x_m, q.y_m, 0.0}, false);
            if (!around.found) return false;
            follow(around, SegmentRole::kTransit, k, v_max);
            return true;
          };
          const Executor::Mark start = ex.mark();
          Executor::Mark approach = start;  // before the move onto the corner the machine is at
          size_t at_corner = from;
          int missed = 0;  // corners in a row left out
          // Each corner reached: the mark before the move onto it, and the corner it came from.
          struct Reached {
            Executor::Mark before;
            size_t came_from;
          };
          std::vector<Reached> trail;
          for (size_t i = 1; i <= n; ++i) {
            const size_t j = (from + i) % n;
            const Executor::Mark before = ex.mark();
            bool reached = false, replaced = false;
            for (const double pull_m : kCornerPullIn_m) {
              // The run's own start is where the machine came onto the ring: it is not moved.
              if (pull_m > 0.0) {
                if (at_corner == from) break;
                ex.Rollback(approach);
                replaced = true;
                // Inward is to the left of a counter-clockwise run, to the right of a reversed one.
                const coverage::Point2 d = inward(at_corner);
                coverage::Point2 moved{r[at_corner].x_m + pull_m * d.x_m,
                                       r[at_corner].y_m + pull_m * d.y_m};
                if (!coverage::Contains(admissible, moved))
                  moved = {r[at_corner].x_m - pull_m * d.x_m, r[at_corner].y_m - pull_m * d.y_m};
                if (!coverage::Contains(admissible, moved)) break;
                try {
                  if (!go(moved)) break;
                } catch (const NoTurnHere&) {
                  continue;
                }
              }
              const Executor::Mark onto = ex.mark();
              try {
                reached = go(r[j]);
              } catch (const NoTurnHere&) {
                ex.Rollback(onto);
                continue;
              }
              if (reached) {
                approach = onto;
                break;
              }
            }
            if (reached) {
              trail.push_back({approach, at_corner});
              at_corner = j;
              missed = 0;
            } else {
              // The corner r[j] is left out: back on the corner the machine was at, as it came
              // there (the approach is laid again, deterministically, if a moved one replaced it),
              // and on to the next corner from there.
              if (replaced) {
                ex.Rollback(approach);
                go(r[at_corner]);
              } else {
                ex.Rollback(before);
              }
              // Two corners in a row out of reach: the machine is stuck where it is (in a bay or
              // a neck too narrow to turn in), and every later move would fail from there. The
              // run goes back corner by corner (at most kStuckBacktrack of them) to one where a
              // quarter turn either way fits, and goes on from there to the corners after the
              // ones it could not reach: the bay is left to the lanes and the mop-up, or reported.
              if (++missed >= 2 && at_corner != from) {
                for (size_t back = 0; back < kStuckBacktrack && !trail.empty(); ++back) {
                  ex.Rollback(trail.back().before);
                  at_corner = trail.back().came_from;
                  trail.pop_back();
                  approach = trail.empty() ? start : trail.back().before;
                  if (CanTurn(ex, k)) break;
                }
                missed = 0;
              }
              continue;
            }
            missed = 0;
          }
        };
        // The edging run first, from the ring's corner nearest the machine, round and back to it.
        size_t first = 0;
        for (size_t i = 1; i < ring.size(); ++i)
          if (std::hypot(ring[i].x_m - here.x_m, ring[i].y_m - here.y_m) <
              std::hypot(ring[first].x_m - here.x_m, ring[first].y_m - here.y_m))
            first = i;
        // Without turns in place the run starts instead on the edge nearest the machine, clear of
        // its corners: a three-point turn onto the edge needs room behind or ahead, which a corner
        // of the admissible centres does not leave.
        if (!options.rotation_in_place && ring.size() >= 3) {
          size_t edge = 0;
          coverage::Point2 best{};
          double best_d = kInf;
          for (size_t i = 0; i < ring.size(); ++i) {
            const coverage::Point2 a = ring[i], b = ring[(i + 1) % ring.size()];
            const double len = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
            if (!(len > 1e-6)) continue;
            const double ux = (b.x_m - a.x_m) / len, uy = (b.y_m - a.y_m) / len;
            const double keep = std::min(1.5, 0.5 * len);
            const double t =
                std::clamp((here.x_m - a.x_m) * ux + (here.y_m - a.y_m) * uy, keep, len - keep);
            const coverage::Point2 q{a.x_m + t * ux, a.y_m + t * uy};
            const double d = std::hypot(q.x_m - here.x_m, q.y_m - here.y_m);
            if (d < best_d) {
              best_d = d;
              best = q;
              edge = i;
            }
          }
          ring.insert(ring.begin() + static_cast<long>(edge) + 1, best);
          first = edge + 1;
          // The run goes the way the machine faces along that edge, so that it starts without a
          // turn: a half turn on the edge, clear of its corners or not, may find no room.
          const coverage::Point2 a = ring[edge], b = ring[(edge + 2) % ring.size()];
          if (std::fabs(WrapAngle(here.heading_rad - std::atan2(b.y_m - a.y_m, b.x_m - a.x_m))) >
              0.5 * dynamics::kPi) {
            std::reverse(ring.begin(), ring.end());
            first = ring.size() - 1 - first;
          }
        }
        const coverage::Point2 corner = ring.empty() ? coverage::Point2{} : ring[first];
        const Route to_ring = router.Plan({here.x_m, here.y_m, here.heading_rad},
                                          {corner.x_m, corner.y_m, 0.0}, false);
        // Without lanes inside the edging run a pass would be the edging run alone, in the same
        // direction every pass: not the cross-trowelling the passes are for.
        // Without turns in place there is no other layout, and a slab too narrow for lanes inside
        // the edging run gets the edging run alone.
        if (inner_strips.issues.empty() &&
            (!inner_strips.ways.empty() || !options.rotation_in_place) && ring.size() >= 3 &&
            to_ring.found) {
          try {
            follow(to_ring, SegmentRole::kTransit, k, v_max);
            edging_run(ring, first);
            // The holes' edging runs, nearest first.
            std::vector<std::vector<coverage::Point2>> hole_rings;
            for (const coverage::Ring& hole : headland_piece.holes) {
              std::vector<coverage::Point2> r = inset(hole);
              if (r.size() >= 3) hole_rings.push_back(std::move(r));
            }
            while (!hole_rings.empty()) {
              size_t best_ring = 0, best_vertex = 0;
              double best_d = kInf;
              for (size_t h = 0; h < hole_rings.size(); ++h)
                for (size_t i = 0; i < hole_rings[h].size(); ++i) {
                  const double d = std::hypot(hole_rings[h][i].x_m - ex.state().x_m,
                                              hole_rings[h][i].y_m - ex.state().y_m);
                  if (d < best_d) {
                    best_d = d;
                    best_ring = h;
                    best_vertex = i;
                  }
                }
              const std::vector<coverage::Point2> r = hole_rings[best_ring];
              hole_rings.erase(hole_rings.begin() + static_cast<long>(best_ring));
              const Route to_hole =
                  router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                              {r[best_vertex].x_m, r[best_vertex].y_m, 0.0}, false);
              if (!to_hole.found) continue;
              // A hole with no room to turn round it is left to the lanes and the mop-up
              // (the pass's coverage is verified either way).
              const Executor::Mark before_hole = ex.mark();
              try {
                follow(to_hole, SegmentRole::kTransit, k, v_max);
                edging_run(r, best_vertex);
                // Without turns in place a run may end in a pocket between a column and its
                // neighbours, facing along the ring, with no room to turn: every later move would
                // fail from there. A run is kept only if the machine can drive from its end to the
                // first lane of the pass (tried, then taken back).
                if (!options.rotation_in_place && !inner_strips.tour_ways.empty()) {
                  const Executor::Mark run_end = ex.mark();
                  const TourPose lane = inner_strips.tour_ways.front().entry.front();
                  const Route away =
                      router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                                  {lane.x_m, lane.y_m, lane.heading_rad}, false);
                  if (!away.found) throw NoTurnHere("no way on from the edging run");
                  follow(away, SegmentRole::kTransit, k, v_max);  // throws where it has no room
                  ex.Rollback(run_end);
                }
              } catch (const NoTurnHere&) {
                ex.Rollback(before_hole);
              }
            }
            const TourPose at{ex.state().x_m, ex.state().y_m, ex.state().heading_rad};
            Drive headland = drive(OrderCells(at, finish, inner_strips.tour_ways, hop, hop_bound),
                                   inner_strips, true);
            double headland_ratio = mop_up();
            // (Stabs finish what the edging run and the lanes leave; where they laid nothing,
            // the pass is not planned, and stabs are no plan of it.)
            if (!options.rotation_in_place && headland_ratio < kMopUpTargetRatio &&
                ex.samples().size() > pass_first_sample)
              headland_ratio = stab_up(headland_ratio);
            keep_better(std::move(headland), headland_ratio, standard);
          } catch (const NoTurnHere& e) {
            ex = standard;
            no_headland =
                std::string("the headland layout needs a turn where none fits: ") + e.what();
          }
        } else {
          ex = standard;
        }
      }
      // Without turns in place and with no headland pass, a corridor can still be shuttled.
      if (!options.rotation_in_place && driven.lanes == 0) {
        // What the headland layout did drive (an edging run that got part of the way round) is
        // kept if the shuttle does not apply: a pass is never dropped for what it could not do.
        const Executor headland_end = ex;
        const double headland_ratio = ratio;
        start_over(before_pass);
        bool shuttled = false;
        try {
          shuttled = shuttle();
        } catch (const NoTurnHere&) {  // a move of the shuttle left the corridor
        }
        if (shuttled) {
          driven.lanes = 2;
          driven.turns = 2;
          ratio = mop_up();
          // What a shuttled pass cannot finish (the corridor's ends, where finishing needs the
          // machine square to the end); the shortfall itself is reported at the end.
          if (ratio < options.min_coverage)
            short_why[k] =
                "the rest (a corridor's ends, which need the machine square to them) cannot be "
                "reached without turning in place, and is left for the edger";
        } else {
          ex = headland_end;
          ratio = headland_ratio;
          not_planned_issue[k] = static_cast<int>(plan.issues.size());
          plan.issues.push_back({k, -1,
                                 "pass " + std::to_string(k) + " has no lanes: " + no_headland +
                                     "; nor is the slab a corridor to shuttle along"});
        }
      }
      // (The executor may have gone back to an earlier candidate's end: pass_coverage is not used
      // again.)
      plan.issues.insert(plan.issues.end(), driven.issues.begin(), driven.issues.end());
      plan.metrics.lane_count += driven.lanes;
      plan.metrics.turn_count += driven.turns;
    }
  }
  if (site.exit) {
    const Route out =
        router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                    {site.exit->x_m, site.exit->y_m, site.exit_heading_rad.value_or(0.0)},
                    site.exit_heading_rad.has_value());
    if (out.found) {
      const Executor before_exit = ex;
      try {
        follow(out, SegmentRole::kTransit, pass_count - 1, v_max);
        if (site.exit_heading_rad)
          ex.RotateTo(*site.exit_heading_rad, SegmentRole::kTransit, pass_count - 1);
      } catch (const NoTurnHere& e) {
        ex = before_exit;
        plan.issues.push_back(
            {pass_count - 1, -1, std::string("the exit is not reached: ") + e.what()});
      }
    } else {
      plan.issues.push_back({pass_count - 1, -1, "the exit cannot be reached: " + out.message});
    }
  }
  plan.segments = ex.segments();

  report(0.85, "simulation");
  plan.trajectory = ex.samples();

  // The pass of each sample: that of the segment in force over the step leading to it.
  plan.sample_pass = SamplePasses(plan.segments, plan.trajectory);

  report(0.9, "verification");
  std::vector<coverage::TimedPose> poses;
  poses.reserve(plan.trajectory.size());
  for (size_t i = 0; i < plan.trajectory.size(); ++i) {
    const auto& s = plan.trajectory[i];
    poses.push_back({s.t_s, s.state.x_m, s.state.y_m, s.state.heading_rad, plan.sample_pass[i]});
  }
  // A lift's end sample is set down, not driven to.
  for (const PlanSegment& seg : plan.segments) {
    if (seg.role != SegmentRole::kLift) continue;
    const double end_s = seg.start_s + seg.duration_s;
    const auto it =
        std::lower_bound(poses.begin(), poses.end(), end_s - 1e-9,
                         [](const coverage::TimedPose& q, double t) { return q.t_s < t; });
    if (it != poses.end()) it->set_down = true;
  }
  const coverage::CoverageReport covered =
      coverage::VerifyCoverage(plan.coverage.region.reachable, poses, footprint);

  PlanMetrics& m = plan.metrics;
  m.pour_area_m2 = plan.coverage.region.pour_area_m2;
  m.reachable_area_m2 = plan.coverage.region.reachable_area_m2;
  m.edge_band_area_m2 = plan.coverage.region.edge_band_area_m2;
  m.covered_area_m2 = covered.covered_area_m2;
  m.coverage_ratio = covered.coverage_ratio;
  for (int k = 0; k < pass_count; ++k) {
    PassMetrics pm{k, 0.0, 0.0};
    for (const auto& p : covered.passes)
      if (p.pass == k) pm = {k, p.covered_area_m2, p.coverage_ratio};
    m.passes.push_back(pm);
  }
  for (size_t i = 1; i < plan.trajectory.size(); ++i)
    m.path_length_m += std::hypot(plan.trajectory[i].state.x_m - plan.trajectory[i - 1].state.x_m,
                                  plan.trajectory[i].state.y_m - plan.trajectory[i - 1].state.y_m);
  m.duration_s = plan.trajectory.empty() ? 0.0 : plan.trajectory.back().t_s;

  report(0.95, "check");
  SetStatus(site, poses, footprint, short_why, not_planned_issue, &plan);
  // On the reachable area as the check measured it, as the coverage figures are.
  m.ideal_duration_s = pass_count * m.reachable_area_m2 / (lane_spacing * v_max);
  m.lower_bound_duration_s =
      LowerBoundDuration_s(machine, options.min_coverage * m.reachable_area_m2, pass_count);
  m.planning_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  report(1.0, "done");
  return plan;
}

const char* PlanStatusName(PlanStatus s) {
  return s == PlanStatus::kComplete ? "complete" : "incomplete";
}

double LowerBoundDuration_s(const dynamics::Machine& machine, double area_m2, int passes) {
  const double r2 = machine.ring_outer_radius_m, l = machine.disc_half_spacing_m;
  // What the two discs cover standing still: two circles of radius R2, 2L apart (less their
  // lens where they overlap).
  double standing_m2 = 2.0 * dynamics::kPi * r2 * r2;
  if (l < r2) {
    const double d = 2.0 * l;
    standing_m2 -=
        2.0 * r2 * r2 * std::acos(d / (2.0 * r2)) - 0.5 * d * std::sqrt(4.0 * r2 * r2 - d * d);
  }
  const double rate_m2ps = 2.0 * r2 * dynamics::DiscSpeedSumBound(machine);
  if (!(rate_m2ps > 0.0) || !std::isfinite(rate_m2ps)) return 0.0;
  return passes * std::max(0.0, area_m2 - standing_m2) / rate_m2ps;
}

PlanRecord RecordOf(const Plan& plan) {
  return {plan.machine,
          plan.options.step_s,
          plan.options.passes,
          plan.segments,
          plan.trajectory,
          plan.sample_pass,
          plan.options.rotation_in_place,
          plan.options.clearance_m};
}

}  // namespace trowel::planner
