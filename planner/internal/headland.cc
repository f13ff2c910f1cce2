// The headland layout of a pass (PassPlanner::Headland): each pass drives once round the edge of
// the piece and round each of its holes (the edging runs: their swath finishes the slab's edge,
// or an obstacle's, and the reach beside it), and its lanes are those coverage lays on the piece
// as if it were the slab, so they stop a reach short of every edge and leave room to U-turn at
// speed between them.
#include <algorithm>
#include <cmath>

#include "planner/internal/pass_planner.h"

namespace trowel::planner::internal {

namespace {

// How far an edging run's corner is moved in, step by step, when the turn there finds no room.
constexpr double kCornerPullIn_m[] = {0.0, 0.015, 0.04, 0.1};

}  // namespace

std::optional<PassCandidate> PassPlanner::Headland(const coverage::CoveragePlan& inner, bool flow,
                                                   std::string* why_not) {
  StartOver();
  // (The flow layout's lanes are joined along the cells' ends where that misses the small holes.)
  const Strips inner_strips =
      StripsOf(inner.passes[k_], flow ? s_.admissible : inner.region.admissible_centres);
  std::vector<coverage::Point2> ring = Inset(scope_.piece.outer);  // CCW
  const size_t first = RingStart(&ring);
  const coverage::Point2 corner = ring.empty() ? coverage::Point2{} : ring[first];
  // (Resuming a run, an edging run that finishes nothing is not driven.)
  const bool run_ring = RunNeeded(ring);
  const Route to_ring =
      run_ring ? s_.router.Plan(here_, {corner.x_m, corner.y_m, 0.0}, false) : Route{};
  // Without lanes inside the edging run a pass would be the edging run alone, in the same
  // direction every pass: not the cross-trowelling the passes are for. Without turns in place
  // there is no other layout, and a slab too narrow for lanes inside the edging run gets the
  // edging run alone.
  if (!inner_strips.issues.empty() || (inner_strips.ways.empty() && s_.options.rotation_in_place) ||
      ring.size() < 3 || (run_ring && !to_ring.found))
    return std::nullopt;
  Moved round;
  if (run_ring) round = Follow(ex_, s_, to_ring, SegmentRole::kTransit, k_, s_.v_max);
  if (run_ring && round) round = EdgingRun(ring, first);
  if (!round) {
    if (why_not) *why_not = "the headland layout needs a turn where none fits: " + round.why();
    return std::nullopt;
  }
  flow_ = flow;
  HoleRuns(inner_strips);
  const coverage::Pose2 at{ex_.state().x_m, ex_.state().y_m, ex_.state().heading_rad};
  Drive headland = DriveTour(StopsOf(Order(inner_strips.tour_ways, at), {}), inner_strips, true);
  double ratio = ex_.time_s() < losing_after_s_ ? (flow ? FlowMopUp() : MopUp()) : 0.0;
  flow_ = false;
  if (ex_.time_s() >= losing_after_s_) return std::nullopt;  // it could not win (Plan)
  // (Stabs finish what the edging run and the lanes leave; where they laid nothing, the pass is
  // not planned, and stabs are no plan of it.)
  if (!s_.options.rotation_in_place && ratio < kMopUpTargetRatio &&
      ex_.samples().size() > pass_first_sample_)
    ratio = StabUp(ratio);
  return Candidate(std::move(headland), ratio);
}

// The edging run's corners, kEdgeInset_m inside the admissible centres' ring (each edge moved in
// by that much), or kEdgeInsetThreePoint_m without turns in place. (A hole's ring runs
// clockwise, so the admissible centres are on its left too.)
std::vector<coverage::Point2> PassPlanner::Inset(const coverage::Ring& outline) const {
  const double edge_inset_m = s_.options.rotation_in_place ? kEdgeInset_m : kEdgeInsetThreePoint_m;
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
    if (coverage::Contains(s_.admissible, q)) out.push_back(q);
  }
  return out;
}

// Where the edging run starts: the ring's corner nearest the machine. Without turns in place it
// starts instead on the edge nearest the machine, clear of its corners (a point put into the
// ring there): a three-point turn onto the edge needs room behind or ahead, which a corner of
// the admissible centres does not leave; and the ring is run the way the machine faces along
// that edge, so that the run starts without a turn (a half turn on the edge, clear of its
// corners or not, may find no room).
size_t PassPlanner::RingStart(std::vector<coverage::Point2>* ring_points) const {
  std::vector<coverage::Point2>& ring = *ring_points;
  size_t first = 0;
  for (size_t i = 1; i < ring.size(); ++i)
    if (std::hypot(ring[i].x_m - here_.x_m, ring[i].y_m - here_.y_m) <
        std::hypot(ring[first].x_m - here_.x_m, ring[first].y_m - here_.y_m))
      first = i;
  if (s_.options.rotation_in_place || ring.size() < 3) return first;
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
        std::clamp((here_.x_m - a.x_m) * ux + (here_.y_m - a.y_m) * uy, keep, len - keep);
    const coverage::Point2 q{a.x_m + t * ux, a.y_m + t * uy};
    const double d = std::hypot(q.x_m - here_.x_m, q.y_m - here_.y_m);
    if (d < best_d) {
      best_d = d;
      best = q;
      edge = i;
    }
  }
  ring.insert(ring.begin() + static_cast<long>(edge) + 1, best);
  first = edge + 1;
  const coverage::Point2 a = ring[edge], b = ring[(edge + 2) % ring.size()];
  if (std::fabs(coverage::WrapAngle(here_.heading_rad - std::atan2(b.y_m - a.y_m, b.x_m - a.x_m))) >
      0.5 * dynamics::kPi) {
    std::reverse(ring.begin(), ring.end());
    first = ring.size() - 1 - first;
  }
  return first;
}

// Drives round a ring from its point `from`, back to it, stopping at each corner and turning
// there towards the next. Where that turn finds no room (without turns in place: a three-point
// turn needs a little room to the side, and a bay may be too small for it), the corner is
// approached again moved in along its bisector by kCornerPullIn_m steps, and then the next corner
// is left out: the run goes on to the one after, straight where that stays admissible, else by a
// route. What a moved or skipped corner leaves is for the lanes and the mop-up, or is reported
// with the pass's coverage; it never cancels the run.
Moved PassPlanner::EdgingRun(const std::vector<coverage::Point2>& r, size_t from) {
  const size_t n = r.size();
  auto inward = [&](size_t j) {
    const std::optional<Corner> c = CornerAt(r[(j + n - 1) % n], r[j], r[(j + 1) % n]);
    return c ? c->bisector : coverage::Point2{0.0, 0.0};
  };
  // Turns towards q where the machine is and drives there: kThere, kNoRoom if a move has no room
  // (part of it laid), kNoWay if q cannot be reached at all.
  enum class Went { kThere, kNoRoom, kNoWay };
  std::string no_room;  // why, for the last kNoRoom
  auto went = [&](Moved m) {
    if (m) return Went::kThere;
    no_room = m.why();
    return Went::kNoRoom;
  };
  auto go = [&](coverage::Point2 q) {
    const coverage::Point2 at{ex_.state().x_m, ex_.state().y_m};
    const double dx = q.x_m - at.x_m, dy = q.y_m - at.y_m;
    if (std::hypot(dx, dy) < 1e-6) return Went::kThere;
    if (StraightIsClear(at, q, s_.admissible)) {
      if (Moved m = ex_.RotateTo(std::atan2(dy, dx), SegmentRole::kTurn, k_); !m) return went(m);
      // Measured again: a three-point turn ends within millimetres of where it began.
      const double ax = q.x_m - ex_.state().x_m, ay = q.y_m - ex_.state().y_m;
      return went(ex_.Advance(std::max(0.0, ax * std::cos(ex_.state().heading_rad) +
                                                ay * std::sin(ex_.state().heading_rad)),
                              s_.lane_speed, SegmentRole::kLane, k_));
    }
    const Route around = RouteFrom(ex_, s_, {q.x_m, q.y_m, 0.0}, false);
    if (!around.found) return Went::kNoWay;
    return went(Follow(ex_, s_, around, SegmentRole::kTransit, k_, s_.v_max));
  };
  const Executor::Mark start = ex_.mark();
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
    const Executor::Mark before = ex_.mark();
    bool reached = false, replaced = false;
    for (const double pull_m : kCornerPullIn_m) {
      // The run's own start is where the machine came onto the ring: it is not moved.
      if (pull_m > 0.0) {
        if (at_corner == from) break;
        ex_.Rollback(approach);
        replaced = true;
        // Inward is to the left of a counter-clockwise run, to the right of a reversed one.
        const coverage::Point2 d = inward(at_corner);
        coverage::Point2 moved{r[at_corner].x_m + pull_m * d.x_m,
                               r[at_corner].y_m + pull_m * d.y_m};
        if (!coverage::Contains(s_.admissible, moved))
          moved = {r[at_corner].x_m - pull_m * d.x_m, r[at_corner].y_m - pull_m * d.y_m};
        if (!coverage::Contains(s_.admissible, moved)) break;
        const Went to_moved = go(moved);
        if (to_moved == Went::kNoWay) break;
        if (to_moved == Went::kNoRoom) continue;
      }
      const Executor::Mark onto = ex_.mark();
      const Went to_corner = go(r[j]);
      if (to_corner == Went::kNoRoom) {
        ex_.Rollback(onto);
        continue;
      }
      reached = to_corner == Went::kThere;
      if (reached) {
        approach = onto;
        break;
      }
    }
    if (reached) {
      trail.push_back({approach, at_corner});
      at_corner = j;
      missed = 0;
      continue;
    }
    // The corner r[j] is left out: back on the corner the machine was at, as it came there (the
    // approach is laid again, deterministically, if a moved one replaced it), and on to the next
    // corner from there.
    if (replaced) {
      ex_.Rollback(approach);
      // (Laid before, so it fits again; if not, the run stops there.)
      if (go(r[at_corner]) == Went::kNoRoom) return Moved::Refused(no_room);
    } else {
      ex_.Rollback(before);
    }
    // Two corners in a row out of reach: the machine is stuck where it is (in a bay or a neck too
    // narrow to turn in), and every later move would fail from there. The run goes back corner
    // by corner (at most kStuckBacktrack of them) to one where a quarter turn either way fits,
    // and goes on from there to the corners after the ones it could not reach: the bay is left
    // to the lanes and the mop-up, or reported.
    if (++missed >= 2 && at_corner != from) {
      for (size_t back = 0; back < kStuckBacktrack && !trail.empty(); ++back) {
        ex_.Rollback(trail.back().before);
        at_corner = trail.back().came_from;
        trail.pop_back();
        approach = trail.empty() ? start : trail.back().before;
        if (CanTurn(ex_, k_)) break;
      }
      missed = 0;
    }
  }
  return {};
}

// The holes' edging runs, nearest first. A hole with no room to turn round it is left to the
// lanes and the mop-up (the pass's coverage is verified either way).
void PassPlanner::HoleRuns(const Strips& inner_strips) {
  std::vector<std::vector<coverage::Point2>> hole_rings;
  for (const coverage::Ring& hole : scope_.piece.holes) {
    if (flow_ && SwervesRound(hole)) continue;  // the flow layout swerves round it
    std::vector<coverage::Point2> r = Inset(hole);
    if (r.size() >= 3 && RunNeeded(r)) hole_rings.push_back(std::move(r));
  }
  while (!hole_rings.empty()) {
    size_t best_ring = 0, best_vertex = 0;
    double best_d = kInf;
    for (size_t h = 0; h < hole_rings.size(); ++h)
      for (size_t i = 0; i < hole_rings[h].size(); ++i) {
        const double d = std::hypot(hole_rings[h][i].x_m - ex_.state().x_m,
                                    hole_rings[h][i].y_m - ex_.state().y_m);
        if (d < best_d) {
          best_d = d;
          best_ring = h;
          best_vertex = i;
        }
      }
    const std::vector<coverage::Point2> r = hole_rings[best_ring];
    hole_rings.erase(hole_rings.begin() + static_cast<long>(best_ring));
    const Route to_hole = RouteFrom(ex_, s_, {r[best_vertex].x_m, r[best_vertex].y_m, 0.0}, false);
    if (!to_hole.found) continue;
    const Executor::Mark before_hole = ex_.mark();
    // Without turns in place a run may end in a pocket between a column and its neighbours,
    // facing along the ring, with no room to turn: every later move would fail from there. A
    // run is kept only if the machine can drive from its end to the first lane of the pass
    // (tried, then taken back).
    auto way_on = [&]() {
      if (s_.options.rotation_in_place || inner_strips.tour_ways.empty()) return true;
      const Executor::Mark run_end = ex_.mark();
      const coverage::Pose2 lane = inner_strips.tour_ways.front().entry.front();
      const Route away = RouteFrom(ex_, s_, {lane.x_m, lane.y_m, lane.heading_rad}, false);
      const bool on = away.found && Follow(ex_, s_, away, SegmentRole::kTransit, k_, s_.v_max);
      ex_.Rollback(run_end);
      return on;
    };
    if (!Follow(ex_, s_, to_hole, SegmentRole::kTransit, k_, s_.v_max) ||
        !EdgingRun(r, best_vertex) || !way_on())
      ex_.Rollback(before_hole);
  }
}

}  // namespace trowel::planner::internal
