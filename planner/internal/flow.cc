// The flow layout's lanes (PassPlanner::LaneRun): a lane runs straight through where a small hole
// of the admissible centres lies (a column, a drain: SwervesRound) and swerves round it at speed
// (Executor::Swerve), aside and back, instead of being cut there into strips joined by
// stop–turn–go moves. What the swerves leave beside the obstacles is finished by the flow
// layout's mop-up (FlowMopUp): straight runs along the bands a row of columns leaves, then full
// turns in place at what is left, in the order of a short tour.
#include <algorithm>
#include <cmath>

#include "planner/internal/pass_planner.h"

namespace trowel::planner::internal {

namespace {

// How far the machine centre's line stays off a hole it swerves round (the lags carry a swerve a
// few millimetres past its line, and the samples between steps must stay admissible too).
constexpr double kSwerveClear_m = 0.05;
// How far before a hole a swerve's line is already aside, and after it the swerve back begins.
constexpr double kSwerveLead_m = 0.3;

// A stretch of a lane beside one or more small holes: from and to along the lane (m from where
// the run starts), and the least offsets that clear them to the left (> 0) and right (< 0).
struct Passing {
  double from = 0.0, to = 0.0, left = 0.0, right = 0.0;
  double Offset() const { return left < -right ? left : right; }
};

// The stretches of `lane` beside the holes its line meets within distance_m of `o` (along the
// lane from there), merged where they are closer together than a swerve back and out again.
std::vector<Passing> PassingsOf(const std::vector<coverage::Ring>& holes,
                                const coverage::Lane& lane, coverage::Point2 o, double distance_m,
                                const Executor& ex, double v) {
  const double h = lane.heading_rad(), c = std::cos(h), sn = std::sin(h);
  std::vector<Passing> passings;
  for (const coverage::Ring& hole : holes) {
    Passing p{kInf, -kInf, -kInf, kInf};
    for (const coverage::Point2& q : hole.points) {
      const double a = (q.x_m - o.x_m) * c + (q.y_m - o.y_m) * sn;
      const double t = (q.y_m - lane.start.y_m) * c - (q.x_m - lane.start.x_m) * sn;
      p.from = std::min(p.from, a);
      p.to = std::max(p.to, a);
      p.left = std::max(p.left, t + kSwerveClear_m);
      p.right = std::min(p.right, t - kSwerveClear_m);
    }
    if (p.left <= 0.0 || p.right >= 0.0 || p.to < 0.0 || p.from > distance_m) continue;
    passings.push_back(p);
  }
  std::sort(passings.begin(), passings.end(),
            [](const Passing& a, const Passing& b) { return a.from < b.from; });
  // Passed in one, on the side that clears them all with the smaller offset.
  std::vector<Passing> merged;
  for (const Passing& p : passings) {
    if (!merged.empty()) {
      Passing& m = merged.back();
      const double gap = 2.0 * ex.SwerveLength_m(-m.Offset(), v) + 2.0 * kSwerveLead_m;
      if (p.from - m.to < gap) {
        m.to = std::max(m.to, p.to);
        m.left = std::max(m.left, p.left);
        m.right = std::min(m.right, p.right);
        continue;
      }
    }
    merged.push_back(p);
  }
  return merged;
}

// A straight run of the machine centre, from a to b.
struct Run {
  coverage::Point2 a, b;
};

// Runs straight along a long, narrow patch (no wider than two swaths, at least two reaches long
// and twice as long as wide: the band a row of columns leaves along it, where the lanes that
// pass the row stay aside of it), on its principal axis, one for each stretch of the axis where
// the centre is admissible (a band along a row of columns is broken by their holes into one run
// per gap). None for a patch of another shape.
void AxisRuns(const coverage::PolygonWithHoles& patch, const coverage::Region& admissible,
              const coverage::Footprint& footprint, std::vector<Run>* runs) {
  const auto& q = patch.outer.points;
  if (q.size() < 3) return;
  double cx = 0.0, cy = 0.0;
  for (const coverage::Point2& p : q) {
    cx += p.x_m;
    cy += p.y_m;
  }
  cx /= static_cast<double>(q.size());
  cy /= static_cast<double>(q.size());
  double sxx = 0.0, syy = 0.0, sxy = 0.0;
  for (const coverage::Point2& p : q) {
    sxx += (p.x_m - cx) * (p.x_m - cx);
    syy += (p.y_m - cy) * (p.y_m - cy);
    sxy += (p.x_m - cx) * (p.y_m - cy);
  }
  const double th = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
  const double ux = std::cos(th), uy = std::sin(th);
  double a0 = kInf, a1 = -kInf, b0 = kInf, b1 = -kInf;
  for (const coverage::Point2& p : q) {
    const double a = (p.x_m - cx) * ux + (p.y_m - cy) * uy;
    const double b = (p.y_m - cy) * ux - (p.x_m - cx) * uy;
    a0 = std::min(a0, a);
    a1 = std::max(a1, a);
    b0 = std::min(b0, b);
    b1 = std::max(b1, b);
  }
  const double reach = footprint.reach_m(), swath = 2.0 * reach;
  if (a1 - a0 < std::max(2.0 * reach, 2.0 * (b1 - b0)) || b1 - b0 > 2.0 * swath) return;
  const double mid = 0.5 * (b0 + b1);
  auto at = [&](double a) {
    return coverage::Point2{cx + a * ux - mid * uy, cy + a * uy + mid * ux};
  };
  // (The discs reach R2 ahead of the centre and behind it.)
  const double r2 = footprint.disc_radius_m;
  double from = kInf;
  for (double a = a0 + r2;; a += 0.1) {
    const bool last = a >= a1 - r2;
    const bool in = !last && coverage::Contains(admissible, at(a));
    if (in && from == kInf) from = a;
    if (!in && from != kInf) {
      if (a - 0.1 - from >= 0.5) runs->push_back({at(from), at(a - 0.1)});
      from = kInf;
    }
    if (last) break;
  }
}

}  // namespace

std::vector<coverage::Point2> MopUpTour(std::vector<coverage::Point2> targets,
                                        coverage::Point2 from) {
  auto d = [](coverage::Point2 a, coverage::Point2 b) {
    return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
  };
  std::vector<coverage::Point2> tour;
  coverage::Point2 at = from;
  while (!targets.empty()) {
    size_t best = 0;
    for (size_t t = 1; t < targets.size(); ++t)
      if (d(targets[t], at) < d(targets[best], at)) best = t;
    at = targets[best];
    tour.push_back(at);
    targets.erase(targets.begin() + static_cast<long>(best));
  }
  // 2-opt on the open path from `from`: reverse tour[i..j] wherever that shortens it (at most
  // 50 sweeps, which on the sites tried is always enough to stop improving).
  const size_t n = tour.size();
  int sweeps = 0;
  for (bool better = true; better && sweeps < 50; ++sweeps) {
    better = false;
    for (size_t i = 0; i + 1 < n; ++i)
      for (size_t j = i + 1; j < n; ++j) {
        const coverage::Point2 before = i == 0 ? from : tour[i - 1];
        const double now = d(before, tour[i]) + (j + 1 < n ? d(tour[j], tour[j + 1]) : 0.0);
        const double then = d(before, tour[j]) + (j + 1 < n ? d(tour[i], tour[j + 1]) : 0.0);
        if (then < now - 1e-9) {
          std::reverse(tour.begin() + static_cast<long>(i),
                       tour.begin() + static_cast<long>(j) + 1);
          better = true;
        }
      }
  }
  return tour;
}

double PassPlanner::FlowMopUp() {
  double ratio = 0.0;
  std::vector<coverage::PolygonWithHoles> patches;
  PatchesLeft(&ratio, &patches);
  std::vector<Run> runs;
  for (const coverage::PolygonWithHoles& patch : patches)
    AxisRuns(patch, s_.admissible, s_.footprint, &runs);
  // Nearest end first, then on from where each run ends.
  while (!runs.empty() && ex_.time_s() < losing_after_s_) {
    const coverage::Point2 here{ex_.state().x_m, ex_.state().y_m};
    size_t best = 0;
    bool flip = false;
    double best_d = kInf;
    for (size_t i = 0; i < runs.size(); ++i)
      for (const bool f : {false, true}) {
        const coverage::Point2 start = f ? runs[i].b : runs[i].a;
        const double d = std::hypot(start.x_m - here.x_m, start.y_m - here.y_m);
        if (d < best_d) {
          best_d = d;
          best = i;
          flip = f;
        }
      }
    Run r = runs[best];
    runs.erase(runs.begin() + static_cast<long>(best));
    if (flip) std::swap(r.a, r.b);
    const double heading = std::atan2(r.b.y_m - r.a.y_m, r.b.x_m - r.a.x_m);
    const double length = std::hypot(r.b.x_m - r.a.x_m, r.b.y_m - r.a.y_m);
    s_.progress.Poll();
    const Executor::Mark before = ex_.mark();
    const Route to = RouteFrom(ex_, s_, {r.a.x_m, r.a.y_m, heading}, true);
    if (!to.found || !Follow(ex_, s_, to, SegmentRole::kTransit, k_, s_.v_max) ||
        !ex_.RotateTo(heading, SegmentRole::kTurn, k_) ||
        !ex_.Advance(length, s_.lane_speed, SegmentRole::kLane, k_))
      ex_.Rollback(before);
  }
  return MopUp();
}

double PassPlanner::EntryAside(const coverage::Lane& next) const {
  if (!flow_) return 0.0;
  const std::vector<Passing> passings =
      PassingsOf(scope_.swerve_round, next, next.start, next.length_m(), ex_, s_.lane_speed);
  if (passings.empty()) return 0.0;
  const Passing& p = passings.front();
  const double offset = p.Offset();
  return p.from - kSwerveLead_m < ex_.SwerveLength_m(offset, s_.lane_speed) ? offset : 0.0;
}

Moved PassPlanner::LaneRun(const coverage::Lane& lane, double distance_m, bool stop) {
  const double h = lane.heading_rad();
  const int k = k_;
  const double v = s_.lane_speed;
  auto straight = [&](double d) {
    return stop ? ex_.CruiseToStop(d, h, v, SegmentRole::kLane, k)
                : ex_.Cruise(d, h, v, SegmentRole::kLane, k);
  };
  if (!flow_) return straight(distance_m);
  const double c = std::cos(h), sn = std::sin(h);
  const coverage::Point2 o{ex_.state().x_m, ex_.state().y_m};
  auto along = [&]() { return (ex_.state().x_m - o.x_m) * c + (ex_.state().y_m - o.y_m) * sn; };
  const std::vector<Passing> merged = PassingsOf(scope_.swerve_round, lane, o, distance_m, ex_, v);
  const double entered_aside = aside_m_;
  aside_m_ = 0.0;
  // Each stretch swerved round on the side that needs the smaller offset, else on the other,
  // the swerve begun where its line is aside before the stretch, or at once where the lane
  // leaves less room than that (its simulated states decide whether it clears the hole); near
  // the lane's end the machine stays aside. Where neither side fits (the lane runs close by a
  // wall or another hole), the machine stops short of the stretch and is routed round it back
  // onto the lane.
  for (size_t i = 0; i < merged.size(); ++i) {
    const Passing& p = merged[i];
    const Executor::Mark before = ex_.mark();
    bool passed = false;
    const double smaller = p.Offset(), other = smaller == p.left ? p.right : p.left;
    // Out of a U-turn aimed aside (EntryAside), the machine is on that line already.
    const bool on_aside =
        i == 0 && entered_aside != 0.0 &&
        (entered_aside > 0.0 ? entered_aside >= p.left : entered_aside <= p.right);
    for (const double offset : {smaller, other}) {
      if (on_aside && offset != smaller) break;
      if (std::fabs(offset) > kMaxSwerve_m) continue;
      const double out_m = ex_.SwerveLength_m(offset, v);
      if (!std::isfinite(out_m)) continue;
      const double begin = std::max(along(), p.from - kSwerveLead_m - out_m);
      const double back = p.to + kSwerveLead_m;
      const bool stay_aside =
          i + 1 == merged.size() && back + ex_.SwerveLength_m(-offset, v) > distance_m;
      const coverage::Point2 aside{lane.start.x_m - offset * sn, lane.start.y_m + offset * c};
      passed = (on_aside || (ex_.Cruise(begin - along(), h, v, SegmentRole::kLane, k) &&
                             ex_.Swerve(aside, h, v, s_.inside, SegmentRole::kLane, k))) &&
               (stay_aside ||
                ((back <= along() || ex_.Cruise(back - along(), h, v, SegmentRole::kLane, k)) &&
                 ex_.Swerve(lane.start, h, v, s_.inside, SegmentRole::kLane, k)));
      if (passed) break;
      ex_.Rollback(before);
    }
    if (passed) continue;
    const double stop_at = p.from - kSwerveLead_m;
    // (On the lane's line, which a machine out of a U-turn is still settling onto.)
    const double on_line = (o.x_m - lane.start.x_m) * c + (o.y_m - lane.start.y_m) * sn;
    if (stop_at > along())
      if (Moved m = ex_.CruiseToStop(stop_at - along(), h, v, SegmentRole::kLane, k); !m) return m;
    // Back on the lane past the stretch, or further on where the route there finds no room.
    auto on_lane = [&](double a) {
      return coverage::Point2{lane.start.x_m + a * c, lane.start.y_m + a * sn};
    };
    const Executor::Mark stopped = ex_.mark();
    bool round = false;
    for (const double further : {0.0, 1.0, 2.5, 5.0}) {
      double resume = on_line + p.to + kSwerveLead_m + further;
      while (resume < on_line + distance_m && !coverage::Contains(s_.admissible, on_lane(resume)))
        resume += 0.25;
      if (resume > on_line + distance_m) break;
      const coverage::Point2 after = on_lane(resume);
      const Route route = RouteFrom(ex_, s_, {after.x_m, after.y_m, h}, true);
      round = route.found && Follow(ex_, s_, route, SegmentRole::kLane, k, v) &&
              ex_.RotateTo(h, SegmentRole::kTurn, k);
      if (round) break;
      ex_.Rollback(stopped);
    }
    if (!round) return Moved::Refused("no way round an obstacle on the lane");
  }
  return straight(std::max(0.0, distance_m - along()));
}

}  // namespace trowel::planner::internal
