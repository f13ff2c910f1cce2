#include "planner/internal/plan_context.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "dynamics/steady_state.h"

namespace trowel::planner::internal {

using coverage::Lane;
using coverage::Link;

namespace {

// Largest distance a lane end is pulled back so that the straight link to the next lane clears
// the region's boundary (see LinkBetween).
constexpr double kMaxPullBack_m = 0.45;

// How many times a route's leg that strays is split in two and driven again (see Follow).
constexpr int kLegSplits = 3;

// Time of a rest-to-rest bang-bang move covering `amount` (Executor's closed form).
double RestToRest(double amount, double w, double tau_s) {
  if (!(amount > 1e-9)) return 0.0;
  const double t1 = BangBangSwitchTime(amount, w, tau_s);
  return t1 + BangBangBrakeTime(t1, tau_s);
}

// Before a route is driven, two waypoints b, c between a and d give way to one, q, where the
// lines a→b and d→c meet, if a→q and q→d stay admissible and the rest-to-rest moves (closed
// form, as the Executor drives them) take less time. The headings leaving a and arriving at d
// are kept, so the turns there are unchanged.
std::vector<coverage::Point2> FewerStops(std::vector<coverage::Point2> w, const SiteSetting& s) {
  auto leg_s = [&](coverage::Point2 a, coverage::Point2 b) {
    return RestToRest(std::hypot(b.x_m - a.x_m, b.y_m - a.y_m), s.v_max, s.surge_tau_s);
  };
  auto turn_s = [&](coverage::Point2 a, coverage::Point2 b, coverage::Point2 c) {
    const double in = std::atan2(b.y_m - a.y_m, b.x_m - a.x_m);
    const double out = std::atan2(c.y_m - b.y_m, c.x_m - b.x_m);
    return RestToRest(std::fabs(coverage::WrapAngle(out - in)), s.yaw_max, s.yaw_tau_s);
  };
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
      if (after_s < before_s - 1e-6 && StraightIsClear(a, q, s.admissible) &&
          StraightIsClear(q, d, s.admissible)) {
        w[i] = q;
        w.erase(w.begin() + static_cast<long>(i) + 1);
        merged = true;
      }
    }
  }
  return w;
}

// A route's leg, driven and judged on its simulated samples; one that strays off the admissible
// centres (a heading error, from a turn begun while the machine was still moving, grows along
// it) is laid again as two halves, up to `splits` times.
Moved Leg(Executor& ex, coverage::Point2 to, double speed, SegmentRole role, int pass, int splits) {
  const Executor::Mark before = ex.mark();
  const coverage::Point2 from{ex.state().x_m, ex.state().y_m};
  Moved moved = ex.MoveTo({to.x_m, to.y_m}, speed, role, pass);
  if (moved || splits == 0 || std::hypot(to.x_m - from.x_m, to.y_m - from.y_m) < 0.5) return moved;
  ex.Rollback(before);
  if (Moved m = Leg(ex, {0.5 * (from.x_m + to.x_m), 0.5 * (from.y_m + to.y_m)}, speed, role, pass,
                    splits - 1);
      !m)
    return m;
  return Leg(ex, to, speed, role, pass, splits - 1);
}

}  // namespace

void Progress::Report(double fraction, const std::string& stage) {
  // Never backwards, though a pass may be driven more than once.
  fraction = std::max(fraction, last_fraction_);
  last_fraction_ = fraction;
  last_stage_ = stage;
  if (callback_ && !callback_(fraction, stage)) throw PlanCancelled();
}

double SiteSetting::PassProgress(size_t piece_index, int k, double done) const {
  return 0.2 + 0.6 * (static_cast<double>(piece_index) + (k + done) / pass_count) /
                   static_cast<double>(piece_count);
}

std::string SiteSetting::PassStage(int k) const {
  return "pass " + std::to_string(k + 1) + " of " + std::to_string(pass_count);
}

Route RouteFrom(const Executor& ex, const SiteSetting& s, const coverage::Pose2& to,
                bool goal_heading_matters) {
  return s.router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad}, to,
                       goal_heading_matters);
}

Moved Follow(Executor& ex, const SiteSetting& s, const Route& route, SegmentRole role, int pass,
             double speed) {
  std::vector<coverage::Point2> w;
  w.push_back({ex.state().x_m, ex.state().y_m});
  for (size_t i = 1; i < route.waypoints.size(); ++i)
    w.push_back({route.waypoints[i].x_m, route.waypoints[i].y_m});
  w = FewerStops(std::move(w), s);
  for (size_t i = 1; i < w.size(); ++i)
    if (Moved m = Leg(ex, w[i], speed, role, pass, kLegSplits); !m) return m;
  return {};
}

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

coverage::Pose2 EntryOf(const CellWay& w) {
  const Lane& l = w.lanes.front();
  return {l.start.x_m, l.start.y_m, l.heading_rad()};
}
coverage::Pose2 ExitOf(const CellWay& w) {
  const Lane& l = w.lanes.back();
  return {l.end.x_m, l.end.y_m, l.heading_rad()};
}

std::string CellName(int pass, int cell) {
  return "pass " + std::to_string(pass + 1) + " cell " + std::to_string(cell);
}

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

bool CanTurn(Executor& ex, int pass) {
  const Executor::Mark here = ex.mark();
  for (const double quarter : {0.5 * dynamics::kPi, -0.5 * dynamics::kPi}) {
    const bool fits = ex.RotateBy(quarter, SegmentRole::kTurn, pass).made();
    ex.Rollback(here);
    if (fits) return true;
  }
  return false;
}

double MeanWidth_m(const coverage::PolygonWithHoles& patch) {
  double perimeter = 0.0;
  auto add = [&](const coverage::Ring& ring) {
    for (size_t i = 0; i < ring.points.size(); ++i) {
      const coverage::Point2 a = ring.points[i], b = ring.points[(i + 1) % ring.points.size()];
      perimeter += std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    }
  };
  add(patch.outer);
  for (const coverage::Ring& hole : patch.holes) add(hole);
  return perimeter > 0.0 ? 2.0 * coverage::Area(patch) / perimeter : 0.0;
}

std::function<bool(const dynamics::State&)> FitsAtHeading(const coverage::Site& site,
                                                          const coverage::Footprint& footprint,
                                                          double margin_m,
                                                          const coverage::Region& admissible) {
  auto discs = std::make_shared<std::optional<coverage::Region>>();
  const double l = footprint.half_spacing_m;
  return [&site, &admissible, footprint, margin_m, l, discs](const dynamics::State& q) {
    if (WithinRegion(admissible, {q.x_m, q.y_m}, kStrayTolerance_m)) return true;
    if (!discs->has_value()) *discs = coverage::DiscCentres(site, footprint, margin_m);
    const double nx = -std::sin(q.heading_rad) * l, ny = std::cos(q.heading_rad) * l;
    return WithinRegion(**discs, {q.x_m + nx, q.y_m + ny}, kStrayTolerance_m) &&
           WithinRegion(**discs, {q.x_m - nx, q.y_m - ny}, kStrayTolerance_m);
  };
}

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

bool SwervesRound(const coverage::Ring& hole) {
  const auto& p = hole.points;
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t j = i + 1; j < p.size(); ++j)
      if (std::hypot(p[i].x_m - p[j].x_m, p[i].y_m - p[j].y_m) > kMaxSwerveHole_m) return false;
  return p.size() >= 3;
}

}  // namespace trowel::planner::internal
