// Without turns in place, what the mop-up's full turns leave (a full turn is a series of
// three-point turns, which a bay's corner, a neck or a taper has no room for) is finished by
// stabs: the machine drives straight into the patch, as far as the admissible centres allow,
// along a heading that sweeps the discs over it, and backs out the same way, with no turn there.
// The patches are sampled on a grid; from the machine, the nearest sample left is taken, and the
// stabs that would sweep it are scored on the samples they sweep (the straight swath: each
// disc's centre L to the side of the machine's line, within R2 of it): the best few are tried,
// each kept if it is driven on the admissible centres (a route to its start, a turn there onto
// its line, the stab and the way back), else taken back. What no stab sweeps is left.
#include <algorithm>
#include <cmath>

#include "planner/internal/pass_planner.h"

namespace trowel::planner::internal {

namespace {

// The patches' samples every kStabGrid_m; for each sample, stabs ending at the admissible centre
// nearest it and at up to kStabEnds more (nearest the samples about it, kStabEndSpacing_m apart),
// on kStabHeadings headings, ended kStabPullBack_m short of the admissible centres' edge,
// kStabShortest_m to kStabLength_m long (their clearance sampled every kStabStep_m); a sample
// counts as swept kStabSweepMargin_m inside a disc's swath, and a stab sweeping fewer than
// kStabLeast is not tried. The best kStabCandidates of them are tried, at most kStabTries in all
// per round, kStabRounds rounds.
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

struct Stab {
  coverage::Point2 from, to;  // the stab's start (where it backs out to) and its end
  int score = 0;
  double distance_m = 0.0;  // from the machine to the start, straight
  double length_m = 0.0;
};

// The swath of a stab: what its discs sweep, a margin inside their edge.
struct Swath {
  double r2 = 0.0, half = 0.0;
  // Whether the stab sweeps p.
  bool Sweeps(const Stab& st, coverage::Point2 p) const {
    const double len = std::hypot(st.to.x_m - st.from.x_m, st.to.y_m - st.from.y_m);
    const double nx = -(st.to.y_m - st.from.y_m) / len, ny = (st.to.x_m - st.from.x_m) / len;
    for (const double side : {-half, half}) {
      const coverage::Point2 a{st.from.x_m + side * nx, st.from.y_m + side * ny};
      const coverage::Point2 b{st.to.x_m + side * nx, st.to.y_m + side * ny};
      if (coverage::DistanceToSegment(p, a, b) <= r2) return true;
    }
    return false;
  }
};

// Where the machine backs out to must leave it clear of the admissible centres' edge, to be
// routed on from.
bool Roomy(const coverage::Region& admissible, coverage::Point2 p) {
  for (int i = 0; i < 8; ++i) {
    const double a = 0.25 * dynamics::kPi * i;
    if (!coverage::Contains(admissible,
                            {p.x_m + kStabRoom_m * std::cos(a), p.y_m + kStabRoom_m * std::sin(a)}))
      return false;
  }
  return true;
}

// The patches' samples (each patch's centre where no grid point falls inside it), kept where the
// piece of the admissible centres the machine is on can reach them (the slab's other pieces are
// said to be left out).
std::vector<coverage::Point2> SpotsOf(const std::vector<coverage::PolygonWithHoles>& patches,
                                      const coverage::PolygonWithHoles& piece, double reach_m) {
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
  std::vector<coverage::Point2> reachable;
  for (const coverage::Point2& p : spots)
    if (DistanceTo(piece, p) <= reach_m) reachable.push_back(p);
  return reachable;
}

// The stabs that sweep the sample q, scored on the samples about it, best first; `at` is where
// the machine is, `like_failed` says whether a stab is like one that could not be driven.
std::vector<Stab> StabsThrough(coverage::Point2 q, const std::vector<coverage::Point2>& spots,
                               const coverage::Region& admissible, double reach_m,
                               const Swath& swath, coverage::Point2 at,
                               const std::function<bool(const Stab&)>& like_failed) {
  auto away = [&](coverage::Point2 p) { return std::hypot(p.x_m - at.x_m, p.y_m - at.y_m); };
  // The stabs' ends: the admissible centres nearest q and nearest the samples about it.
  std::vector<coverage::Point2> ends{NearestAdmissible(admissible, q)};
  for (size_t i = 0, taken = 0; i < spots.size() && taken < kStabEnds; ++i) {
    if (std::hypot(spots[i].x_m - q.x_m, spots[i].y_m - q.y_m) > reach_m) continue;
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
    if (std::hypot(p.x_m - q.x_m, p.y_m - q.y_m) <= kStabAlongEdge_m + 2.0 * reach_m)
      about_q.push_back(p);
  std::vector<Stab> stabs;
  for (const coverage::Point2& e : ends) {
    // Every kStabHeadings-th of a turn, and both ways along the admissible centres' edge nearest
    // the end (a sliver along a slanted edge is swept along it). The edge's stabs run
    // kStabEdgeInset_m inside it and may be longer, up to kStabAlongEdge_m: they drive the edge
    // again.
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
        const coverage::Point2 left{e.x_m - kStabEdgeInset_m * uy, e.y_m + kStabEdgeInset_m * ux};
        const coverage::Point2 right{e.x_m + kStabEdgeInset_m * uy, e.y_m - kStabEdgeInset_m * ux};
        end = coverage::Contains(admissible, left) ? left : right;
      }
      const double longest = heading.along_edge ? kStabAlongEdge_m : kStabLongest_m;
      // The end pulled back a little along the line, and the start as far back as the
      // admissible centres stay clear (sampled: the executor judges the drive).
      const coverage::Point2 to{end.x_m - kStabPullBack_m * ux, end.y_m - kStabPullBack_m * uy};
      if (!coverage::Contains(admissible, to)) continue;
      // (A shorter stab sweeps part of what a longer one on its line does: if the longest does
      // not sweep q, none does.)
      if (!swath.Sweeps({{to.x_m - longest * ux, to.y_m - longest * uy}, to}, q)) continue;
      double clear = 0.0;
      while (clear < longest + kStabStep_m &&
             coverage::Contains(admissible, {to.x_m - (clear + kStabStep_m) * ux,
                                             to.y_m - (clear + kStabStep_m) * uy}))
        clear += kStabStep_m;
      // A short stab, and where the line runs on clear, a long one that starts in the open, out
      // of a bay or a neck, where the turn onto the line finds room.
      const double full = std::min(longest, clear - kStabStep_m);
      const double short_m = heading.along_edge ? full : std::min(kStabLength_m, full);
      for (const double length : {short_m, full}) {
        if (length < kStabShortest_m || (length == full && full < short_m + 1.0 && short_m != full))
          continue;
        Stab st{{to.x_m - length * ux, to.y_m - length * uy}, to, 0, 0.0, length};
        if (!Roomy(admissible, st.from) || !swath.Sweeps(st, q) || like_failed(st)) continue;
        for (const auto& p : about_q) st.score += swath.Sweeps(st, p) ? 1 : 0;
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
  return stabs;
}

// The stabs end wherever the last patch was, a taper's tip perhaps, where the next pass would
// begin with no room for its edging run: before another pass the machine goes back to where they
// began, facing as it did there, or as near that as it can. The turn onto that heading is made
// there, or, where it has no room, on the line a little behind or ahead, the machine then driving
// straight onto the spot; else it arrives however the route brings it.
void BackTo(Executor& ex, const SiteSetting& s, const dynamics::State& spot, int k) {
  const Executor::Mark stabbed = ex.mark();
  const double ux = std::cos(spot.heading_rad), uy = std::sin(spot.heading_rad);
  for (const double off_m : kStabReturnTurnAt_m) {
    const coverage::Point2 turn_at{spot.x_m + off_m * ux, spot.y_m + off_m * uy};
    if (!coverage::Contains(s.admissible, turn_at)) continue;
    const Route back = RouteFrom(ex, s, {turn_at.x_m, turn_at.y_m, 0.0}, false);
    if (!back.found) continue;
    auto onto_line = [&]() -> Moved {
      if (Moved m = Follow(ex, s, back, SegmentRole::kTransit, k, s.v_max); !m) return m;
      if (Moved m = ex.RotateTo(spot.heading_rad, SegmentRole::kTransit, k); !m) return m;
      const double c = std::cos(ex.state().heading_rad), sn = std::sin(ex.state().heading_rad);
      const double along = (spot.x_m - ex.state().x_m) * c + (spot.y_m - ex.state().y_m) * sn;
      return along > 0.0 ? ex.Advance(along, s.v_max, SegmentRole::kTransit, k)
                         : ex.Back(-along, SegmentRole::kTransit, k);
    };
    if (onto_line()) return;
    ex.Rollback(stabbed);
  }
  const Route back = RouteFrom(ex, s, {spot.x_m, spot.y_m, 0.0}, false);
  if (back.found && !Follow(ex, s, back, SegmentRole::kTransit, k, s.v_max)) ex.Rollback(stabbed);
}

}  // namespace

double PassPlanner::StabUp(double known_ratio) {
  double ratio = known_ratio;
  const Swath swath{s_.footprint.disc_radius_m - kStabSweepMargin_m, s_.footprint.half_spacing_m};
  const double reach_m = s_.footprint.reach_m();
  // The marks before each stab kept: the last ones are taken back if the machine cannot turn
  // where they leave it (every later move would fail from there).
  std::vector<Executor::Mark> kept_stabs;
  const dynamics::State stabs_start = ex_.state();
  for (int round = 0; round < kStabRounds; ++round) {
    std::vector<coverage::PolygonWithHoles> patches;
    PatchesLeft(&ratio, &patches);
    if (patches.empty() || ratio >= kMopUpTargetRatio) break;
    std::vector<coverage::Point2> spots = SpotsOf(patches, scope_.piece, reach_m);
    int tries = 0;
    // The stabs tried this round that could not be driven: one along nearly the same line would
    // not be either, and is not tried.
    std::vector<Stab> failed;
    auto like_failed = [&](const Stab& st) {
      for (const Stab& f : failed)
        if (std::hypot(f.to.x_m - st.to.x_m, f.to.y_m - st.to.y_m) < kStabLike_m &&
            std::hypot(f.from.x_m - st.from.x_m, f.from.y_m - st.from.y_m) < kStabLike_m)
          return true;
      return false;
    };
    while (!spots.empty() && tries < kStabTries) {
      s_.progress.Poll();
      const coverage::Point2 at{ex_.state().x_m, ex_.state().y_m};
      size_t nearest = 0;
      auto away = [&](coverage::Point2 p) { return std::hypot(p.x_m - at.x_m, p.y_m - at.y_m); };
      for (size_t i = 1; i < spots.size(); ++i)
        if (away(spots[i]) < away(spots[nearest])) nearest = i;
      const coverage::Point2 q = spots[nearest];
      const std::vector<Stab> stabs =
          StabsThrough(q, spots, s_.admissible, reach_m, swath, at, like_failed);
      const Stab* kept = nullptr;
      for (size_t c = 0; c < stabs.size() && c < kStabCandidates && !kept; ++c) {
        ++tries;
        const Stab& st = stabs[c];
        const Route to = RouteFrom(ex_, s_, {st.from.x_m, st.from.y_m, 0.0}, false);
        if (!to.found) {
          failed.push_back(st);
          continue;
        }
        const Executor::Mark before_stab = ex_.mark();
        // Kept only if driven whole and the machine is left clear of the centres' edge.
        if (Follow(ex_, s_, to, SegmentRole::kTransit, k_, s_.v_max) &&
            ex_.MoveTo({st.to.x_m, st.to.y_m}, s_.lane_speed, SegmentRole::kTurn, k_) &&
            ex_.MoveTo({st.from.x_m, st.from.y_m}, s_.v_max, SegmentRole::kTurn, k_) &&
            Roomy(s_.admissible, {ex_.state().x_m, ex_.state().y_m})) {
          kept_stabs.push_back(before_stab);
          kept = &st;
        } else {
          ex_.Rollback(before_stab);
          failed.push_back(st);
        }
      }
      // The samples the stab kept sweeps are done; without one, q is left (with what the best
      // stab would have swept: no other sweeps much of it).
      const Stab* done = kept ? kept : (stabs.empty() ? nullptr : &stabs.front());
      std::vector<coverage::Point2> left;
      for (size_t i = 0; i < spots.size(); ++i)
        if (i != nearest && !(done && swath.Sweeps(*done, spots[i]))) left.push_back(spots[i]);
      spots = std::move(left);
    }
  }
  if (!kept_stabs.empty()) {
    bool taken_back = false;
    for (size_t back = 0; back < kStuckBacktrack && !kept_stabs.empty() && !CanTurn(ex_, k_);
         ++back) {
      ex_.Rollback(kept_stabs.back());
      kept_stabs.pop_back();
      taken_back = true;
    }
    if (taken_back) {  // measured again from the pass's start: the raster cannot forget
      pass_coverage_ = scope_.blank;
      fed_ = pass_first_sample_;
      PatchesLeft(&ratio);
    }
  }
  if (!kept_stabs.empty() && k_ + 1 < s_.pass_count) BackTo(ex_, s_, stabs_start, k_);
  return ratio;
}

}  // namespace trowel::planner::internal
