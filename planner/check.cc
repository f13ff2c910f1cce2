#include "planner/check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>

#include "coverage/region.h"
#include "coverage/verification.h"
#include "dynamics/steady_state.h"
#include "planner/plan.h"

namespace trowel::planner {
namespace {

using coverage::Point2;

// Distance between segments ab and cd.
double SegmentDistance(Point2 a, Point2 b, Point2 c, Point2 d) {
  auto cross = [](Point2 o, Point2 p, Point2 q) {
    return (p.x_m - o.x_m) * (q.y_m - o.y_m) - (p.y_m - o.y_m) * (q.x_m - o.x_m);
  };
  const double d1 = cross(c, d, a), d2 = cross(c, d, b), d3 = cross(a, b, c), d4 = cross(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return 0.0;
  return std::min({coverage::DistanceToSegment(a, c, d), coverage::DistanceToSegment(b, c, d),
                   coverage::DistanceToSegment(c, a, b), coverage::DistanceToSegment(d, a, b)});
}

// The boundaries a disc must keep away from, bucketed on a grid so that each query looks only at
// nearby edges. An edge carries the extra distance (clearance) it demands.
class BoundaryIndex {
 public:
  explicit BoundaryIndex(double cell_m) : cell_m_(cell_m) {}

  void AddRing(const coverage::Ring& ring, double extra_m, const std::string& what) {
    const auto& p = ring.points;
    for (size_t i = 0; i < p.size(); ++i) AddEdge(p[i], p[(i + 1) % p.size()], extra_m, what);
  }
  void AddCircle(Point2 centre, double radius_m, double extra_m, const std::string& what) {
    circles_.push_back({centre, radius_m + extra_m, what});
  }

  // Smallest (distance from the moving disc's rim to a boundary) along the disc centre's move
  // from a to b, and what that boundary is.
  double Clearance(Point2 a, Point2 b, double disc_radius_m, std::string* what) const {
    double best = std::numeric_limits<double>::infinity();
    const double reach = disc_radius_m + max_extra_m_;
    const long x0 = Key(std::min(a.x_m, b.x_m) - reach), x1 = Key(std::max(a.x_m, b.x_m) + reach);
    const long y0 = Key(std::min(a.y_m, b.y_m) - reach), y1 = Key(std::max(a.y_m, b.y_m) + reach);
    for (long gx = x0; gx <= x1; ++gx)
      for (long gy = y0; gy <= y1; ++gy) {
        const auto it = grid_.find({gx, gy});
        if (it == grid_.end()) continue;
        for (int e : it->second) {
          const Edge& edge = edges_[e];
          const double d = SegmentDistance(a, b, edge.a, edge.b) - disc_radius_m - edge.extra_m;
          if (d < best) {
            best = d;
            if (what) *what = edge.what;
          }
        }
      }
    for (const Circle& c : circles_) {
      const double d = coverage::DistanceToSegment(c.centre, a, b) - disc_radius_m - c.radius_m;
      if (d < best) {
        best = d;
        if (what) *what = c.what;
      }
    }
    return best;
  }

 private:
  struct Edge {
    Point2 a, b;
    double extra_m;
    std::string what;
  };
  struct Circle {
    Point2 centre;
    double radius_m;
    std::string what;
  };
  long Key(double v) const { return static_cast<long>(std::floor(v / cell_m_)); }
  void AddEdge(Point2 a, Point2 b, double extra_m, const std::string& what) {
    const int index = static_cast<int>(edges_.size());
    edges_.push_back({a, b, extra_m, what});
    max_extra_m_ = std::max(max_extra_m_, extra_m);
    // Register the edge in every grid cell its bounding box touches.
    for (long gx = Key(std::min(a.x_m, b.x_m)); gx <= Key(std::max(a.x_m, b.x_m)); ++gx)
      for (long gy = Key(std::min(a.y_m, b.y_m)); gy <= Key(std::max(a.y_m, b.y_m)); ++gy)
        grid_[{gx, gy}].push_back(index);
  }

  double cell_m_;
  double max_extra_m_ = 0.0;
  std::vector<Edge> edges_;
  std::vector<Circle> circles_;
  std::map<std::pair<long, long>, std::vector<int>> grid_;
};

std::string ObstacleLabel(const coverage::Obstacle& o, size_t index) {
  std::string label = "obstacle " + std::to_string(o.feature_index >= 0 ? o.feature_index
                                                                        : static_cast<int>(index));
  if (!o.name.empty()) label += " (\"" + o.name + "\")";
  return label;
}

}  // namespace

std::vector<int> SamplePasses(const std::vector<PlanSegment>& segments,
                              const std::vector<dynamics::Sample>& trajectory) {
  std::vector<int> passes(trajectory.size(), 0);
  size_t seg = 0;
  for (size_t i = 0; i < trajectory.size(); ++i) {
    while (seg + 1 < segments.size() &&
           trajectory[i].t_s > segments[seg].start_s + segments[seg].duration_s + 1e-9)
      ++seg;
    passes[i] = segments.empty() ? 0 : segments[seg].pass;
  }
  return passes;
}

CheckReport CheckPlan(const coverage::Site& site, const PlanRecord& plan,
                      const CheckOptions& options) {
  CheckReport r;
  const dynamics::Machine& m = plan.machine;

  // Turning: the steady turn radius of every command, against L where turns in place are out.
  r.min_turn_radius_m = std::numeric_limits<double>::infinity();
  std::string first_turn;
  for (size_t i = 0; i < plan.segments.size(); ++i) {
    std::string why;
    if (!dynamics::ValidateCommand(m, plan.segments[i].command, &why)) continue;  // replay says
    const double radius = std::fabs(dynamics::SteadyStateOf(m, plan.segments[i].command).radius_m);
    r.min_turn_radius_m = std::min(r.min_turn_radius_m, radius);
    if (radius < m.disc_half_spacing_m * (1.0 - 1e-6)) {
      ++r.turns_in_place;
      if (first_turn.empty()) {
        char message[200];
        std::snprintf(message, sizeof message,
                      "segments[%zu] turns with radius %.3g m, below L = %g m, in a plan made "
                      "without turns in place",
                      i, radius, m.disc_half_spacing_m);
        first_turn = message;
      }
    }
  }
  r.turning_ok = plan.rotation_in_place || r.turns_in_place == 0;

  // Sampling.
  r.sampling_ok = !plan.trajectory.empty();
  for (size_t i = 1; i < plan.trajectory.size(); ++i)
    r.max_sample_spacing_s =
        std::max(r.max_sample_spacing_s, plan.trajectory[i].t_s - plan.trajectory[i - 1].t_s);
  if (r.max_sample_spacing_s > options.max_sample_spacing_s + 1e-9) r.sampling_ok = false;

  // Replay each segment from the sampled state at its start.
  r.replay_ok = r.sampling_ok;
  auto sample_at = [&](double t) -> const dynamics::Sample* {
    const auto it = std::lower_bound(plan.trajectory.begin(), plan.trajectory.end(), t - 1e-9,
                                     [](const dynamics::Sample& s, double v) { return s.t_s < v; });
    if (it == plan.trajectory.end() || std::fabs(it->t_s - t) > 1e-9) return nullptr;
    return &*it;
  };
  for (const PlanSegment& seg : plan.segments) {
    std::string why;
    if (!dynamics::ValidateCommand(m, seg.command, &why)) {
      r.replay_ok = false;
      if (r.first_violation.empty())
        r.first_violation = "segment at t = " + std::to_string(seg.start_s) + " s: " + why;
      continue;
    }
    const dynamics::Sample* a = sample_at(seg.start_s);
    const dynamics::Sample* b = sample_at(seg.start_s + seg.duration_s);
    if (!a || !b) {
      r.sampling_ok = r.replay_ok = false;
      continue;
    }
    const dynamics::State end =
        dynamics::Propagate(m, a->state, seg.command, seg.duration_s, plan.step_s);
    r.max_replay_error_m =
        std::max(r.max_replay_error_m, std::hypot(end.x_m - b->state.x_m, end.y_m - b->state.y_m));
    r.max_replay_heading_error_rad =
        std::max(r.max_replay_heading_error_rad,
                 std::fabs(WrapAngle(end.heading_rad - b->state.heading_rad)));
  }
  if (r.max_replay_error_m > options.replay_tolerance_m) r.replay_ok = false;

  // Contact, at the simulator's own step along the whole replay from the first sample.
  BoundaryIndex boundaries(2.0);
  boundaries.AddRing(site.pour.outer, 0.0, "the slab edge");
  for (size_t h = 0; h < site.pour.holes.size(); ++h)
    boundaries.AddRing(site.pour.holes[h], 0.0, "blockout " + std::to_string(h));
  for (size_t i = 0; i < site.obstacles.size(); ++i) {
    const coverage::Obstacle& o = site.obstacles[i];
    if (o.is_circle()) {
      boundaries.AddCircle(o.centre, o.radius_m, o.clearance_m, ObstacleLabel(o, i));
    } else {
      boundaries.AddRing(o.polygon.outer, o.clearance_m, ObstacleLabel(o, i));
    }
  }
  r.contact_ok = !plan.trajectory.empty();
  r.min_clearance_m = std::numeric_limits<double>::infinity();
  if (!plan.trajectory.empty()) {
    dynamics::State s = plan.trajectory.front().state;
    double t = plan.trajectory.front().t_s;
    auto discs = [&](const dynamics::State& st) {
      const auto c = dynamics::DiscCentresAt(m, st.x_m, st.y_m, st.heading_rad);
      return std::pair<Point2, Point2>{{c.left_x_m, c.left_y_m}, {c.right_x_m, c.right_y_m}};
    };
    auto judge = [&](const dynamics::State& from, const dynamics::State& to) {
      const auto [l0, r0] = discs(from);
      const auto [l1, r1] = discs(to);
      for (const auto& [p, q] : {std::pair{l0, l1}, std::pair{r0, r1}}) {
        // Commands outside the model's range (a tampered tilt) can make the replay diverge to
        // NaN: no clearance can be measured there, and it is contact as far as the check goes.
        if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(q.x_m) ||
            !std::isfinite(q.y_m)) {
          ++r.contact_violations;
          r.min_clearance_m = -std::numeric_limits<double>::infinity();
          if (r.first_violation.empty()) {
            std::ostringstream msg;
            msg << "at t = " << t << " s the replayed disc position is not finite";
            r.first_violation = msg.str();
          }
          continue;
        }
        // A disc must also stay inside the pour and outside every obstacle, not merely away from
        // their edges.
        std::string what;
        double c = boundaries.Clearance(p, q, m.ring_outer_radius_m, &what);
        if (!coverage::Contains(site.pour, q)) {
          c = -1.0;
          what = "the slab (a disc centre left it)";
        }
        for (const coverage::Obstacle& o : site.obstacles)
          if (!o.is_circle() && coverage::Contains(o.polygon, q)) {
            c = -1.0;
            what = "an obstacle (a disc centre is inside it)";
          }
        r.min_clearance_m = std::min(r.min_clearance_m, c);
        if (c < -1e-6) {
          ++r.contact_violations;
          if (r.first_violation.empty()) {
            std::ostringstream msg;
            msg << "at t = " << t << " s a disc touches " << what << " (" << -c << " m too close)";
            r.first_violation = msg.str();
          }
        }
      }
    };
    judge(s, s);
    for (const PlanSegment& seg : plan.segments) {
      // Step as the simulator does (full steps, the last one shortened), judging every step.
      double left = seg.duration_s;
      while (left > 0.0) {
        const double h = left > plan.step_s * (1.0 + 1e-9) ? plan.step_s : left;
        const dynamics::State next = dynamics::Propagate(m, s, seg.command, h, plan.step_s);
        t += h;
        left -= h;
        judge(s, next);
        s = next;
      }
    }
    r.contact_ok = r.contact_violations == 0;
  }

  // Coverage of the reachable region, derived anew from the site.
  const coverage::Footprint footprint = CoverageFootprintOf(m);
  const coverage::Reachability region = coverage::ReachableRegion(site, footprint);
  std::vector<coverage::TimedPose> poses;
  poses.reserve(plan.trajectory.size());
  for (size_t i = 0; i < plan.trajectory.size(); ++i) {
    const auto& st = plan.trajectory[i].state;
    poses.push_back({plan.trajectory[i].t_s, st.x_m, st.y_m, st.heading_rad,
                     i < plan.sample_pass.size() ? plan.sample_pass[i] : 0});
  }
  const coverage::CoverageReport covered =
      coverage::VerifyCoverage(region.reachable, poses, footprint);
  r.coverage_ratio = covered.coverage_ratio;
  if (!r.turning_ok && r.first_violation.empty()) r.first_violation = first_turn;
  r.coverage_ok = region.reachable_area_m2 > 0.0;
  for (int k = 0; k < plan.passes; ++k) {
    double ratio = 0.0;
    for (const auto& p : covered.passes)
      if (p.pass == k) ratio = p.coverage_ratio;
    r.pass_coverage_ratio.push_back(ratio);
    if (ratio < options.min_coverage_ratio) r.coverage_ok = false;
  }
  return r;
}

}  // namespace trowel::planner
