// Planning the rest of an interrupted run (PlanRest): what is left of each pass, the parts of its
// lanes that lie beside it, and which edging runs still finish something.
#include <algorithm>
#include <cmath>

#include "coverage/region.h"
#include "coverage/verification.h"
#include "planner/internal/pass_planner.h"

namespace trowel::planner::internal {

namespace {

// A kept stretch of a lane runs on this far past the patch it is kept for, either way: the lane
// is at speed and on its line where it passes the patch.
constexpr double kRunOn_m = 0.3;
// Two kept stretches of one lane closer than this are one: stopping, turning away and coming
// back costs more than driving the gap.
constexpr double kBridge_m = 4.0;
// A kept stretch is at least this long (a lane end's turn finishes the rest of a short patch).
constexpr double kShortestStretch_m = 0.5;

}  // namespace

PassLeft LeftOf(const SiteSetting& s, const CoveredBefore& before,
                const coverage::Region& piece_reachable, int k, double enough) {
  coverage::Region to_do = coverage::Without(piece_reachable, before.done);
  PassLeft left{coverage::TrajectoryCoverage(to_do, s.footprint), {}, false};
  if (to_do.empty()) {
    left.finished = true;
    return left;
  }
  // The logged sweep as the check takes it (check.cc, SweepOfLoggedPoses): the pose moving
  // linearly in position and heading from one logged pose to the next, in steps of at most
  // 0.02 rad of heading.
  std::vector<coverage::TimedPose> swept;
  const LoggedPose* previous = nullptr;
  for (const LoggedPose& q : before.logged) {
    if (q.pass != k) {
      previous = nullptr;
      continue;
    }
    if (!previous || q.after_gap) {
      swept.push_back({q.t_s, q.x_m, q.y_m, q.heading_rad, k, true});
    } else {
      const LoggedPose& a = *previous;
      const double turn = coverage::WrapAngle(q.heading_rad - a.heading_rad);
      const int steps = std::clamp(static_cast<int>(std::ceil(std::fabs(turn) / 0.02)), 1, 400);
      for (int n = 1; n <= steps; ++n) {
        const double f = static_cast<double>(n) / steps;
        swept.push_back({a.t_s + f * (q.t_s - a.t_s), a.x_m + f * (q.x_m - a.x_m),
                         a.y_m + f * (q.y_m - a.y_m), a.heading_rad + f * turn, k, false});
      }
    }
    previous = &q;
  }
  left.raster.Extend(swept);
  const coverage::CoverageReport report = left.raster.Report();
  // Tracking noise frays the edge of what the log swept, and where that edge is the slab's (an
  // edging run's outer side) it leaves a strip a raster cell or two wide along it: no reason to
  // drive a lane or a run again. A patch is kept where it is wider than that (its area over half
  // its perimeter, its mean width, above kThinPatch_m); the mop-up still sees the strips.
  // Patches below kMopUpNoise_m2, which no mop-up goes for, are left out of the region the pass's
  // raster measures: noise strewn along the logged sweep would otherwise hold every layout short
  // of kMopUpTargetRatio on a small slab (the check measures them all the same, exactly).
  coverage::Region specks;
  for (const coverage::PolygonWithHoles& patch : report.uncovered) {
    const double area = coverage::Area(patch);
    if (area < kMopUpNoise_m2) specks.push_back(patch);
    if (area >= kMopUpNoise_m2 && MeanWidth_m(patch) > kThinPatch_m) left.patches.push_back(patch);
  }
  double ratio = report.coverage_ratio;
  if (!specks.empty()) {
    left.raster = coverage::TrajectoryCoverage(coverage::Without(to_do, specks), s.footprint);
    left.raster.Extend(swept);
    ratio = left.raster.Report().coverage_ratio;
  }
  left.finished = ratio >= std::min(enough, kMopUpTargetRatio) || left.patches.empty();
  return left;
}

namespace {

// Where the line through `o` along the unit vector (ux, uy) runs inside the patches: the
// intervals of the distance along it, each patch read even-odd over all its rings.
std::vector<std::pair<double, double>> InsideAlong(
    const std::vector<coverage::PolygonWithHoles>& patches, coverage::Point2 o, double ux,
    double uy) {
  std::vector<std::pair<double, double>> inside;
  std::vector<double> crossings;
  for (const coverage::PolygonWithHoles& patch : patches) {
    crossings.clear();
    auto ring_crossings = [&](const coverage::Ring& ring) {
      const auto& r = ring.points;
      for (size_t i = 0; i < r.size(); ++i) {
        const coverage::Point2 p = r[i], q = r[(i + 1) % r.size()];
        const double tp = -(p.x_m - o.x_m) * uy + (p.y_m - o.y_m) * ux;
        const double tq = -(q.x_m - o.x_m) * uy + (q.y_m - o.y_m) * ux;
        if ((tp > 0.0) == (tq > 0.0)) continue;
        const double sp = (p.x_m - o.x_m) * ux + (p.y_m - o.y_m) * uy;
        const double sq = (q.x_m - o.x_m) * ux + (q.y_m - o.y_m) * uy;
        crossings.push_back(sp + (0.0 - tp) * (sq - sp) / (tq - tp));
      }
    };
    ring_crossings(patch.outer);
    for (const coverage::Ring& hole : patch.holes) ring_crossings(hole);
    std::sort(crossings.begin(), crossings.end());
    for (size_t i = 0; i + 1 < crossings.size(); i += 2)
      inside.push_back({crossings[i], crossings[i + 1]});
  }
  return inside;
}

}  // namespace

coverage::PassPlan LanesLeft(const coverage::PassPlan& lanes,
                             const std::vector<coverage::PolygonWithHoles>& patches,
                             double lane_spacing_m) {
  coverage::PassPlan out = lanes;
  out.lanes.clear();
  out.links.clear();  // (the planner lays its own links between the lanes it drives)
  // The band is read on five lines along the lane, a quarter of the spacing apart: a patch
  // thinner than that between two of them is left to the mop-up.
  const double band_m = 0.5 * lane_spacing_m;
  for (const coverage::Lane& lane : lanes.lanes) {
    const double len = lane.length_m();
    if (!(len > 0.0)) continue;
    const double ux = (lane.end.x_m - lane.start.x_m) / len,
                 uy = (lane.end.y_m - lane.start.y_m) / len;
    std::vector<std::pair<double, double>> stretches;
    for (const double across : {-band_m, -0.5 * band_m, 0.0, 0.5 * band_m, band_m}) {
      const coverage::Point2 o{lane.start.x_m - across * uy, lane.start.y_m + across * ux};
      for (auto [lo, hi] : InsideAlong(patches, o, ux, uy)) {
        // (A patch past the lane's end is finished by the turn there.)
        lo = std::clamp(lo - kRunOn_m, 0.0, len);
        hi = std::clamp(hi + kRunOn_m, 0.0, len);
        if (hi - lo < kShortestStretch_m) {
          if (lo <= 0.0)
            hi = std::min(len, kShortestStretch_m);
          else if (hi >= len)
            lo = std::max(0.0, len - kShortestStretch_m);
          else
            hi = std::min(len, lo + kShortestStretch_m);
        }
        stretches.push_back({lo, hi});
      }
    }
    std::sort(stretches.begin(), stretches.end());
    std::vector<std::pair<double, double>> merged;
    for (const auto& st : stretches) {
      if (!merged.empty() && st.first <= merged.back().second + kBridge_m)
        merged.back().second = std::max(merged.back().second, st.second);
      else
        merged.push_back(st);
    }
    for (const auto& [lo, hi] : merged) {
      coverage::Lane piece = lane;
      piece.start = {lane.start.x_m + lo * ux, lane.start.y_m + lo * uy};
      piece.end = {lane.start.x_m + hi * ux, lane.start.y_m + hi * uy};
      out.lanes.push_back(piece);
    }
  }
  return out;
}

bool PassPlanner::RunNeeded(const std::vector<coverage::Point2>& ring) const {
  if (!scope_.left_before) return true;
  // The run's swath reaches L + R2 to either side; a run that was driven before leaves what is
  // left about that far from its line, so only a patch well inside the swath calls for it.
  const double within_m = 0.7 * s_.footprint.reach_m();
  for (size_t i = 0; i < ring.size(); ++i) {
    const coverage::Point2 a = ring[i], b = ring[(i + 1) % ring.size()];
    const double len = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    const int steps = std::max(1, static_cast<int>(std::ceil(len / 0.5)));
    for (int j = 0; j < steps; ++j) {
      const double f = static_cast<double>(j) / steps;
      const coverage::Point2 p{a.x_m + f * (b.x_m - a.x_m), a.y_m + f * (b.y_m - a.y_m)};
      for (const coverage::PolygonWithHoles& patch : *scope_.left_before)
        if (DistanceTo(patch, p) < within_m) return true;
    }
  }
  return false;
}

std::optional<PassCandidate> PassPlanner::Continued() {
  const std::vector<PlanSegment>& segments = scope_.continuing->continuation;
  const std::vector<dynamics::State>& starts = scope_.continuing->continuation_starts;
  auto in_pass = [&](size_t j) {
    return j < segments.size() && segments[j].pass == k_ && segments[j].role != SegmentRole::kLift;
  };
  constexpr double kRunUpMin_m = 2.0;
  // Run-ups from rest to the lane speed: on the reference machine at 1.13 m/s, 3.3 m leaves it
  // 1.1 cm/s short, 4 m 5 mm/s, 6 m under 1 mm/s. The shorter is tried first; the along-track lag
  // a join leaves carries on through the plan's U-turns.
  constexpr double kRunUpShort_m = 4.0, kRunUpSure_m = 6.0;
  // A lane's end is taken up where its slip and yaw rate are below this (m/s, rad/s): without
  // turns in place the plan's lanes end still settling from the arcs before them (|w| about
  // 0.04 m/s); the run-up's own, near none, carries a few centimetres' difference on.
  constexpr double kSettling = 0.05;
  // How near the plan's pose a run-up must bring the machine: routed without turns in place, it
  // squares up by pivots that leave it a few millimetres off the line (5.1 mm measured).
  constexpr double kJoin_m = 0.01;
  // At rest to `tolerance` in every speed: the plan's stops at rest are so to rounding (1e-9),
  // but a shuttle's reversals only to about 1e-4 (a machine routed there arrives at rest: the
  // difference is far below what the check allows at a stop, 1e-3); the executor's stops (after
  // CruiseToStop) to 1e-6.
  auto at_rest = [](const dynamics::State& q, double tolerance) {
    return std::fabs(q.u_mps) < tolerance && std::fabs(q.w_mps) < tolerance &&
           std::fabs(q.omega_radps) < tolerance;
  };
  // Takes the plan up at segment j, if the machine can be brought to where and how the plan is
  // there: a segment that starts at rest (routed to), or one that starts cruising straight,
  // forwards or backwards (|w|, |Ω| below kSettling), with a run-up behind it along its line
  // (routed to the run-up's start at rest and cruised up: Executor::Cruise arrives moving). Lays
  // nothing where it cannot.
  auto take_up = [&](size_t j) {
    const dynamics::State& q = starts[j];
    const Executor::Mark before = ex_.mark();
    bool taken = false;
    if (at_rest(q, 5e-4)) {
      const Route to = RouteFrom(ex_, s_, {q.x_m, q.y_m, q.heading_rad}, true);
      taken = to.found && Follow(ex_, s_, to, SegmentRole::kTransit, k_, s_.v_max) &&
              ex_.RotateTo(q.heading_rad, SegmentRole::kTransit, k_);
    } else if (std::fabs(q.w_mps) < kSettling && std::fabs(q.omega_radps) < kSettling &&
               std::fabs(q.u_mps) > 0.1) {
      // (Along the way of travel: a shuttle's lanes run backwards too.)
      const double way = q.u_mps > 0.0 ? 1.0 : -1.0;
      const double c = way * std::cos(q.heading_rad), sn = way * std::sin(q.heading_rad);
      const dynamics::State& here = ex_.state();
      const double along = (q.x_m - here.x_m) * c + (q.y_m - here.y_m) * sn;
      const double across = std::fabs(-(q.x_m - here.x_m) * sn + (q.y_m - here.y_m) * c);
      // Run-ups tried in turn: from where the machine stands, on the line to 1 cm (a lane cut
      // short: squared up to its heading, not routed); from just ahead of it, within 1 m of the
      // line (a machine pushed aside); from far enough behind the join for the surge lag to die
      // out; and along the plan's own lane into the run.
      struct RunUp {
        double length_m;
        bool routed;
      };
      std::vector<RunUp> run_ups;
      if (across < 0.01) run_ups.push_back({along, false});
      if (across < 1.0) run_ups.push_back({along - 0.3, true});
      for (const double sure_m : {kRunUpShort_m, kRunUpSure_m})
        if (across < 1.0) run_ups.push_back({sure_m, true});
      if (j > 0 && segments[j - 1].role == SegmentRole::kLane &&
          segments[j - 1].primitive == dynamics::Primitive::kLine)
        run_ups.push_back({std::hypot(q.x_m - starts[j - 1].x_m, q.y_m - starts[j - 1].y_m), true});
      for (const RunUp& run_up : run_ups) {
        if (run_up.length_m < kRunUpMin_m) continue;
        const coverage::Pose2 from{q.x_m - run_up.length_m * c, q.y_m - run_up.length_m * sn,
                                   q.heading_rad};
        const Route to = run_up.routed ? RouteFrom(ex_, s_, from, true) : Route{};
        // (Cruised from where the machine then stands: squaring up to the heading without a
        // turn in place moves it a little.)
        taken = (!run_up.routed ||
                 (to.found && Follow(ex_, s_, to, SegmentRole::kTransit, k_, s_.v_max))) &&
                ex_.RotateTo(q.heading_rad, SegmentRole::kTransit, k_) &&
                ex_.Cruise(
                    std::max(0.0, (q.x_m - ex_.state().x_m) * c + (q.y_m - ex_.state().y_m) * sn),
                    q.heading_rad, q.u_mps, SegmentRole::kLane, k_);
        // Taken up only where the machine is where the plan was, and about as fast.
        const dynamics::State& at = ex_.state();
        taken = taken && std::hypot(at.x_m - q.x_m, at.y_m - q.y_m) < kJoin_m &&
                std::fabs(at.u_mps - q.u_mps) < 0.01 &&
                std::fabs(coverage::WrapAngle(at.heading_rad - q.heading_rad)) < 0.002;
        if (taken) break;
        ex_.Rollback(before);
      }
    }
    if (!taken) ex_.Rollback(before);
    return taken;
  };
  // Where the plan drove off the admissible centres (a shuttle's lines run on into a corridor's
  // ends, PassPlanner::Shuttle), its segment is played confined as the plan was there: to where
  // the machine fits facing as it does. The segments that start or end there.
  std::vector<char> reaches_in(segments.size(), 0);
  for (size_t i = 0; i < segments.size() && i < starts.size(); ++i)
    reaches_in[i] =
        !s_.confined(starts[i]) || (i + 1 < starts.size() && !s_.confined(starts[i + 1]));
  auto play = [&](size_t i) {
    if (!reaches_in[i]) return ex_.Play(segments[i]);
    ex_.Confine(s_.fits);
    Moved played = ex_.Play(segments[i]);
    ex_.Confine(s_.confined);
    return played;
  };
  StartOver();
  Drive d;
  bool any = false;
  // (From the pass's first segment in what the plan still holds: a later pass's start.)
  size_t j = 0;
  while (j < segments.size() && segments[j].pass != k_) ++j;
  while (in_pass(j) && ex_.time_s() < losing_after_s_) {
    // (Where the machine stands, at rest, before the take-up, and the lanes and turns by then.)
    Executor::Mark stood = ex_.mark();
    int lanes_by_stood = d.lanes, turns_by_stood = d.turns;
    while (in_pass(j) && !take_up(j)) ++j;
    if (!in_pass(j)) break;
    any = true;
    // Played on until the pass ends, or a segment strays (a take-up is never exact, and a long
    // chain of U-turns carries the difference on): that one is taken back, and the plan taken
    // up again further on.
    // The machine must be at rest to be taken up again: where the segment that strayed began
    // with it moving, it is stopped there along its heading, or, failing that, the play goes
    // back to where it last stood.
    SegmentRole previous = SegmentRole::kTransit;
    for (; in_pass(j) && ex_.time_s() < losing_after_s_; ++j) {
      s_.progress.Poll();
      const Executor::Mark before = ex_.mark();
      if (!play(j)) {
        ex_.Rollback(before);
        const dynamics::State& q = ex_.state();
        if (!at_rest(q, 1e-6)) {
          const bool stopped =
              q.u_mps > 0.0 && std::fabs(q.omega_radps) < 0.01 &&
              ex_.CruiseToStop(0.0, q.heading_rad, std::clamp(q.u_mps, 1e-3, s_.v_max),
                               SegmentRole::kTransit, k_) &&
              std::fabs(ex_.state().omega_radps) < 1e-3;
          if (!stopped) {
            ex_.Rollback(stood);
            d.lanes = lanes_by_stood;
            d.turns = turns_by_stood;
          }
        }
        ++j;
        break;
      }
      if (at_rest(ex_.state(), 1e-6)) {
        stood = ex_.mark();
        lanes_by_stood = d.lanes;
        turns_by_stood = d.turns;
      }
      // (Lanes and turns counted as runs of segments of that role.)
      if (segments[j].role != previous && segments[j].role == SegmentRole::kLane) ++d.lanes;
      if (segments[j].role != previous && segments[j].role == SegmentRole::kTurn) ++d.turns;
      previous = segments[j].role;
    }
  }
  if (!any) return std::nullopt;
  const double ratio = MopUp();
  return Candidate(std::move(d), ratio);
}

}  // namespace trowel::planner::internal
