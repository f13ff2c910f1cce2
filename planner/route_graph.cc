#include "planner/internal/route_graph.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <queue>
#include <utility>

namespace trowel::planner::internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Nodes sit this much further out than the clearance, so that rounding never puts a node just
// under the threshold it is tested against (rounding here is ~1e-14 m).
constexpr double kNodeSlack_m = 1e-7;

Point2 Sub(Point2 a, Point2 b) { return {a.x_m - b.x_m, a.y_m - b.y_m}; }
Point2 Add(Point2 a, Point2 b) { return {a.x_m + b.x_m, a.y_m + b.y_m}; }
Point2 Scale(Point2 a, double s) { return {a.x_m * s, a.y_m * s}; }
double Dot(Point2 a, Point2 b) { return a.x_m * b.x_m + a.y_m * b.y_m; }
double Cross(Point2 a, Point2 b) { return a.x_m * b.y_m - a.y_m * b.x_m; }
// sqrt, not hypot: coordinates here are metres on a slab, far from overflow, and hypot's
// care costs a fifth of a plan's time in the clearance tests.
double Norm(Point2 a) { return std::sqrt(a.x_m * a.x_m + a.y_m * a.y_m); }
// Unit normal on the left of a -> b (toward the region's interior).
Point2 LeftNormal(Point2 a, Point2 b) {
  const Point2 d = Sub(b, a);
  const double n = Norm(d);
  return {-d.y_m / n, d.x_m / n};
}

// Mitred offset of vertex v between edges (prev -> v) and (v -> next), interior on the left:
// the point at distance `offset` from both edge lines, or nullopt for a spike.
std::optional<Point2> MitredOffset(Point2 prev, Point2 v, Point2 next, double offset) {
  const Point2 n1 = LeftNormal(prev, v), n2 = LeftNormal(v, next);
  const double denom = 1.0 + Dot(n1, n2);
  if (denom < 1e-9) return std::nullopt;
  return Add(v, Scale(Add(n1, n2), offset / denom));
}

// Smallest rotation between the two headings, in [0, π].
double TurnAngle(double from_rad, double to_rad) {
  return std::fabs(coverage::WrapAngle(to_rad - from_rad));
}

double Bearing(Point2 from, Point2 to) { return std::atan2(to.y_m - from.y_m, to.x_m - from.x_m); }

// A copy of the ring with the region's interior on its left: outer rings CCW, holes CW.
coverage::Ring Oriented(const coverage::Ring& ring, bool hole) {
  coverage::Ring out = ring;
  const double area = coverage::SignedArea(ring);
  if ((area < 0.0) != hole) std::reverse(out.points.begin(), out.points.end());
  return out;
}

}  // namespace

double EndThreshold(const BoundaryIndex& index, double clearance_m, Point2 p) {
  return std::min(clearance_m, std::max(kMinClearance_m, index.Clearance(p) - kEndSlack_m)) *
         (1.0 - 1e-9);
}

// ---------------------------------------------------------------------------------------------
// BoundaryIndex

BoundaryIndex::BoundaryIndex(const coverage::Region& region, double max_clearance_m)
    : max_clearance_m_(max_clearance_m) {
  for (size_t c = 0; c < region.size(); ++c) {
    coverage::PolygonWithHoles polygon;
    polygon.outer = Oriented(region[c].outer, false);
    for (const coverage::Ring& hole : region[c].holes)
      polygon.holes.push_back(Oriented(hole, true));
    region_.push_back(polygon);
    auto add_ring = [&](const coverage::Ring& ring) {
      const int first = static_cast<int>(edges_.size());
      const size_t n = ring.points.size();
      for (size_t k = 0; k < n; ++k) {
        BoundaryEdge e;
        e.a = ring.points[k];
        e.b = ring.points[(k + 1) % n];
        e.prev = first + static_cast<int>((k + n - 1) % n);
        e.next = first + static_cast<int>((k + 1) % n);
        e.component = static_cast<int>(c);
        edges_.push_back(e);
      }
    };
    add_ring(polygon.outer);
    for (const coverage::Ring& hole : polygon.holes) add_ring(hole);
  }
  bounds_ = coverage::Bounds(region_);
  if (edges_.empty()) return;

  // About one edge per cell on average, at most 512 cells a side.
  const double pad = max_clearance_m_ + 1e-6;
  origin_x_ = bounds_.min_x_m - pad;
  origin_y_ = bounds_.min_y_m - pad;
  const double w = bounds_.max_x_m - bounds_.min_x_m + 2.0 * pad;
  const double h = bounds_.max_y_m - bounds_.min_y_m + 2.0 * pad;
  cell_m_ = std::max({std::sqrt(w * h / static_cast<double>(edges_.size())), w / 512.0, h / 512.0});
  nx_ = std::max(1, static_cast<int>(std::ceil(w / cell_m_)));
  ny_ = std::max(1, static_cast<int>(std::ceil(h / cell_m_)));

  auto cell_range = [&](const BoundaryEdge& e, int* x0, int* x1, int* y0, int* y1) {
    auto cx = [&](double x) {
      return std::clamp(static_cast<int>(std::floor((x - origin_x_) / cell_m_)), 0, nx_ - 1);
    };
    auto cy = [&](double y) {
      return std::clamp(static_cast<int>(std::floor((y - origin_y_) / cell_m_)), 0, ny_ - 1);
    };
    *x0 = cx(std::min(e.a.x_m, e.b.x_m) - pad);
    *x1 = cx(std::max(e.a.x_m, e.b.x_m) + pad);
    *y0 = cy(std::min(e.a.y_m, e.b.y_m) - pad);
    *y1 = cy(std::max(e.a.y_m, e.b.y_m) + pad);
  };
  std::vector<int> counts(static_cast<size_t>(nx_) * ny_ + 1, 0);
  for (const BoundaryEdge& e : edges_) {
    int x0, x1, y0, y1;
    cell_range(e, &x0, &x1, &y0, &y1);
    for (int ix = x0; ix <= x1; ++ix)
      for (int iy = y0; iy <= y1; ++iy) ++counts[static_cast<size_t>(iy) * nx_ + ix + 1];
  }
  cell_start_.assign(counts.size(), 0);
  for (size_t k = 1; k < counts.size(); ++k) cell_start_[k] = cell_start_[k - 1] + counts[k];
  cell_edges_.assign(static_cast<size_t>(cell_start_.back()), -1);
  std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t k = 0; k < edges_.size(); ++k) {
    int x0, x1, y0, y1;
    cell_range(edges_[k], &x0, &x1, &y0, &y1);
    for (int ix = x0; ix <= x1; ++ix)
      for (int iy = y0; iy <= y1; ++iy)
        cell_edges_[static_cast<size_t>(fill[static_cast<size_t>(iy) * nx_ + ix]++)] =
            static_cast<int>(k);
  }
}

double BoundaryIndex::Clearance(Point2 p) const {
  // Every edge within the grid's padding of p is filed under p's cell, so when the nearest edge
  // of that cell is within the padding it is the nearest of all; otherwise scan every edge.
  const double gx = std::floor((p.x_m - origin_x_) / cell_m_);
  const double gy = std::floor((p.y_m - origin_y_) / cell_m_);
  if (gx >= 0.0 && gy >= 0.0 && gx < nx_ && gy < ny_) {
    const size_t cell = static_cast<size_t>(gy) * nx_ + static_cast<size_t>(gx);
    double best = kInf;
    for (int k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
      const BoundaryEdge& e = edges_[static_cast<size_t>(cell_edges_[static_cast<size_t>(k)])];
      best = std::min(best, coverage::DistanceToSegment(p, e.a, e.b));
    }
    if (best <= max_clearance_m_) return best;
  }
  double best = kInf;
  for (const BoundaryEdge& e : edges_)
    best = std::min(best, coverage::DistanceToSegment(p, e.a, e.b));
  return best;
}

bool BoundaryIndex::Inside(Point2 p) const { return coverage::Contains(region_, p); }

int BoundaryIndex::ComponentOf(Point2 p) const {
  for (size_t c = 0; c < region_.size(); ++c)
    if (coverage::Contains(region_[c], p)) return static_cast<int>(c);
  return -1;
}

bool BoundaryIndex::SegmentClear(Point2 a, Point2 b, double threshold_m) const {
  assert(threshold_m > 0.0 && threshold_m <= max_clearance_m_ * (1.0 + 1e-12));
  if (edges_.empty()) return false;
  // Columns of cells are visited from a's toward b's, so callers put first the end where a
  // blocking edge is likeliest; the test itself is symmetric.
  const bool backward = a.x_m > b.x_m;
  const bool down = a.y_m > b.y_m;
  if (backward) std::swap(a, b);
  const double seg_min_y = std::min(a.y_m, b.y_m) - threshold_m;
  const double seg_max_y = std::max(a.y_m, b.y_m) + threshold_m;
  const double seg_min_x = a.x_m - threshold_m, seg_max_x = b.x_m + threshold_m;
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
  // Every edge within threshold of a point of the segment sits in that point's cell (edges are
  // filed under every cell their padded box meets), so visiting the cells the segment passes
  // through, column by column, finds all of them. A little slack covers rounding at cell
  // borders; visiting more cells than needed is harmless.
  const double slack = 1e-9 * cell_m_;
  auto cx = [&](double x) {
    return std::clamp(static_cast<int>(std::floor((x - origin_x_) / cell_m_)), 0, nx_ - 1);
  };
  auto cy = [&](double y) {
    return std::clamp(static_cast<int>(std::floor((y - origin_y_) / cell_m_)), 0, ny_ - 1);
  };
  const int ix0 = cx(a.x_m - slack), ix1 = cx(b.x_m + slack);
  for (int step = 0; step <= ix1 - ix0; ++step) {
    const int ix = backward ? ix1 - step : ix0 + step;
    double y_lo, y_hi;
    if (dx <= 0.0) {
      y_lo = std::min(a.y_m, b.y_m);
      y_hi = std::max(a.y_m, b.y_m);
    } else {
      const double xl = std::max(a.x_m, origin_x_ + ix * cell_m_ - slack);
      const double xr = std::min(b.x_m, origin_x_ + (ix + 1) * cell_m_ + slack);
      const double t0 = std::clamp((xl - a.x_m) / dx, 0.0, 1.0);
      const double t1 = std::clamp((xr - a.x_m) / dx, 0.0, 1.0);
      y_lo = std::min(a.y_m + t0 * dy, a.y_m + t1 * dy);
      y_hi = std::max(a.y_m + t0 * dy, a.y_m + t1 * dy);
    }
    const int iy0 = cy(y_lo - slack), iy1 = cy(y_hi + slack);
    for (int row = 0; row <= iy1 - iy0; ++row) {
      const int iy = down ? iy1 - row : iy0 + row;
      const size_t cell = static_cast<size_t>(iy) * nx_ + ix;
      for (int k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
        const BoundaryEdge& e = edges_[static_cast<size_t>(cell_edges_[static_cast<size_t>(k)])];
        if (std::max(e.a.x_m, e.b.x_m) < seg_min_x || std::min(e.a.x_m, e.b.x_m) > seg_max_x ||
            std::max(e.a.y_m, e.b.y_m) < seg_min_y || std::min(e.a.y_m, e.b.y_m) > seg_max_y)
          continue;
        if (coverage::DistanceBetweenSegments(a, b, e.a, e.b) < threshold_m) return false;
      }
    }
  }
  return true;
}

std::optional<Point2> BoundaryIndex::InteriorPointNear(Point2 p) const {
  if (edges_.empty()) return std::nullopt;
  const bool inside = Inside(p);
  if (inside && Clearance(p) >= kMinClearance_m) return p;
  int nearest = -1;
  double best = kInf, best_t = 0.0;
  for (size_t k = 0; k < edges_.size(); ++k) {
    const BoundaryEdge& e = edges_[k];
    const Point2 ab = Sub(e.b, e.a);
    const double len2 = Dot(ab, ab);
    const double t = len2 > 0.0 ? std::clamp(Dot(Sub(p, e.a), ab) / len2, 0.0, 1.0) : 0.0;
    const double d = Norm(Sub(p, Add(e.a, Scale(ab, t))));
    if (d < best) {
      best = d;
      best_t = t;
      nearest = static_cast<int>(k);
    }
  }
  if (inside && best >= kMinClearance_m) return p;
  if (!inside && best > kEndpointTolerance_m) return std::nullopt;
  // Step a few µm in from the nearest boundary feature. Off a vertex (an end at a corner, to
  // within 10 µm) to its mitred offset corner, a few µm from both edge lines: stepping off along
  // one edge's normal would leave the end beside the corner, where legs arriving over the other
  // edge pass within 1 µm of the vertex. Off an edge along its normal. Whichever lands inside
  // with the minimum clearance first, in that order.
  const BoundaryEdge& e = edges_[static_cast<size_t>(nearest)];
  const BoundaryEdge& before = edges_[static_cast<size_t>(e.prev)];
  const BoundaryEdge& after = edges_[static_cast<size_t>(e.next)];
  const Point2 on_edge = Add(e.a, Scale(Sub(e.b, e.a), best_t));
  const double along = best_t * Norm(Sub(e.b, e.a)), to_b = Norm(Sub(e.b, on_edge));
  const bool at_a = along <= 10.0 * kMinClearance_m, at_b = to_b <= 10.0 * kMinClearance_m;
  for (double step = 2.0 * kMinClearance_m; step <= 16.0 * kMinClearance_m; step *= 2.0) {
    const std::optional<Point2> off_a = MitredOffset(before.a, e.a, e.b, step);
    const std::optional<Point2> off_b = MitredOffset(e.a, e.b, after.b, step);
    const std::optional<Point2> off_edge = Add(on_edge, Scale(LeftNormal(e.a, e.b), step));
    const std::optional<Point2> candidates[] = {at_a ? off_a : std::nullopt,
                                                at_b ? off_b : std::nullopt, off_edge,
                                                along < to_b ? off_a : off_b};
    for (const auto& c : candidates)
      if (c && Inside(*c) && Clearance(*c) >= kMinClearance_m) return c;
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// RouteGraph

RouteGraph::RouteGraph(const coverage::Region& region, double clearance_m)
    : index_(region, clearance_m), clearance_m_(clearance_m) {
  // Nodes: reflex vertices (a right turn with the interior on the left), moved off the boundary.
  const std::vector<BoundaryEdge>& edges = index_.edges();
  for (const BoundaryEdge& out : edges) {
    const BoundaryEdge& in = edges[static_cast<size_t>(out.prev)];
    const Point2 e_in = Sub(in.b, in.a), e_out = Sub(out.b, out.a);
    const double scale = Norm(e_in) * Norm(e_out);
    if (!(scale > 0.0) || Cross(e_in, e_out) >= -1e-12 * scale) continue;
    const auto p = MitredOffset(in.a, out.a, out.b, clearance_m_ + kNodeSlack_m);
    if (!p || !index_.Inside(*p) || index_.Clearance(*p) < clearance_m_) continue;
    nodes_.push_back({*p, out.a, Sub(in.a, out.a), Sub(out.b, out.a), out.component});
  }

  // Arcs: tangent at both ends and clear.
  const int n = static_cast<int>(nodes_.size());
  std::vector<std::vector<GraphArc>> adjacency(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const GraphNode& a = nodes_[static_cast<size_t>(i)];
      const GraphNode& b = nodes_[static_cast<size_t>(j)];
      if (a.component != b.component) continue;
      const Point2 d = Sub(b.p, a.p);
      const double length = Norm(d);
      if (!(length > 0.0) || !Tangent(i, d) || !Tangent(j, d)) continue;
      if (!index_.SegmentClear(a.p, b.p, clearance_m_)) continue;
      adjacency[static_cast<size_t>(i)].push_back({j, length, Bearing(a.p, b.p)});
      adjacency[static_cast<size_t>(j)].push_back({i, length, Bearing(b.p, a.p)});
    }
  }
  arc_start_.assign(static_cast<size_t>(n) + 1, 0);
  for (int i = 0; i < n; ++i)
    arc_start_[static_cast<size_t>(i) + 1] =
        arc_start_[static_cast<size_t>(i)] +
        static_cast<int>(adjacency[static_cast<size_t>(i)].size());
  arcs_.reserve(static_cast<size_t>(arc_start_.back()));
  for (const auto& list : adjacency) arcs_.insert(arcs_.end(), list.begin(), list.end());
}

bool RouteGraph::Tangent(int node, Point2 d) const {
  const GraphNode& v = nodes_[static_cast<size_t>(node)];
  const double s1 = Cross(d, v.to_prev), s2 = Cross(d, v.to_next);
  const double tol = 1e-12 * Norm(d) * (Norm(v.to_prev) + Norm(v.to_next));
  return !((s1 > tol && s2 < -tol) || (s1 < -tol && s2 > tol));
}

EndLegs RouteGraph::LegsOf(Point2 end, double threshold_m) const {
  EndLegs out;
  out.end = end;
  out.threshold_m = threshold_m;
  out.component = index_.ComponentOf(end);
  // An end with the full clearance joins the graph like a node: only legs tangent at the node
  // can be optimal (a bend elsewhere can be cut short). From an end nearer the boundary (a lane
  // end, a perimeter corner) the cut may not be available: its legs may not come closer to the
  // boundary than the end is, so leaving a column along its side can need a non-tangent leg to
  // a nearby corner. Every node is tried from such ends (measured: dropping this costs up to
  // 20 % on ends at round columns). Legs are tested from the end, where they are most often
  // blocked.
  const bool free = threshold_m >= clearance_m_ * (1.0 - 1e-9);
  for (int k = 0; k < static_cast<int>(nodes_.size()); ++k) {
    const GraphNode& node = nodes_[static_cast<size_t>(k)];
    if (node.component != out.component) continue;
    const Point2 d = Sub(node.p, end);
    if (Norm(d) > 0.0 && (!free || Tangent(k, d)) &&
        index_.SegmentClear(end, node.p, std::min(clearance_m_, threshold_m)))
      out.legs.push_back({k, Norm(d), Bearing(end, node.p), Bearing(node.p, end)});
  }
  return out;
}

std::optional<RouteSearchResult> RouteGraph::Straight(const RouteQuery& q) const {
  const double v = q.speed_mps, w = q.yaw_rate_radps;
  auto final_turn = [&](double bearing) {
    return q.goal_heading_rad ? TurnAngle(bearing, *q.goal_heading_rad) / w : 0.0;
  };
  RouteSearchResult result;
  if (Norm(Sub(q.goal, q.start)) == 0.0) {
    result.found = true;
    result.waypoints = {q.start, q.goal};
    result.time_s = final_turn(q.start_heading_rad);
    return result;
  }
  // A clear straight leg is the answer: no route is shorter, and none turns less. A polyline's
  // headings either pass through the bearing b from start to goal (then it turns at least from
  // the start heading to b and on to the goal heading), or its leg bearings span more than a
  // half turn (legs within a half turn add up to a direction between them, never to b), and
  // sweeping that span from the start heading to the goal heading turns at least as much.
  const double end_threshold = std::min(q.start_threshold_m, q.goal_threshold_m);
  if (!index_.SegmentClear(q.start, q.goal, std::min(clearance_m_, end_threshold)))
    return std::nullopt;
  const double b = Bearing(q.start, q.goal);
  result.found = true;
  result.waypoints = {q.start, q.goal};
  result.time_s =
      TurnAngle(q.start_heading_rad, b) / w + Norm(Sub(q.goal, q.start)) / v + final_turn(b);
  return result;
}

RouteSearchResult RouteGraph::Search(const RouteQuery& q) const {
  if (auto straight = Straight(q)) return *straight;  // answered without legs
  return SearchGraph(q, LegsOf(q.start, q.start_threshold_m), LegsOf(q.goal, q.goal_threshold_m));
}

RouteSearchResult RouteGraph::Search(const RouteQuery& q, const EndLegs& start,
                                     const EndLegs& goal) const {
  if (auto straight = Straight(q)) return *straight;
  return SearchGraph(q, start, goal);
}

RouteSearchResult RouteGraph::SearchGraph(const RouteQuery& q, const EndLegs& start,
                                          const EndLegs& goal) const {
  RouteSearchResult result;
  const double v = q.speed_mps, w = q.yaw_rate_radps;
  auto final_turn = [&](double bearing) {
    return q.goal_heading_rad ? TurnAngle(bearing, *q.goal_heading_rad) / w : 0.0;
  };
  if (start.component < 0 || start.component != goal.component) return result;
  const int n = static_cast<int>(nodes_.size());
  const std::vector<EndLegs::Leg>& start_legs = start.legs;
  std::vector<int> goal_leg(static_cast<size_t>(n), -1);
  for (size_t k = 0; k < goal.legs.size(); ++k)
    goal_leg[static_cast<size_t>(goal.legs[k].node)] = static_cast<int>(k);

  // States: [0, A) arcs of the graph (arrived at arcs_[s].to along it), [A, A + S) start legs,
  // A + S the goal reached.
  const int arc_count = static_cast<int>(arcs_.size());
  const int first_start = arc_count;
  const int goal_state = first_start + static_cast<int>(start_legs.size());
  std::vector<double> g(static_cast<size_t>(goal_state) + 1, kInf);
  std::vector<int> parent(g.size(), -1);
  using Entry = std::pair<double, int>;  // (f, state); ties broken by state id
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  auto heuristic = [&](int node) {
    return Norm(Sub(q.goal, nodes_[static_cast<size_t>(node)].p)) / v;
  };
  auto relax = [&](int state, double cost, int from, double h) {
    if (cost < g[static_cast<size_t>(state)]) {
      g[static_cast<size_t>(state)] = cost;
      parent[static_cast<size_t>(state)] = from;
      open.push({cost + h, state});
    }
  };
  for (size_t k = 0; k < start_legs.size(); ++k) {
    const EndLegs::Leg& leg = start_legs[k];
    relax(first_start + static_cast<int>(k),
          TurnAngle(q.start_heading_rad, leg.out_bearing_rad) / w + leg.length_m / v, -1,
          heuristic(leg.node));
  }

  std::vector<char> closed(g.size(), 0);
  auto node_of = [&](int state) {
    return state < first_start ? arcs_[static_cast<size_t>(state)].to
                               : start_legs[static_cast<size_t>(state - first_start)].node;
  };
  auto bearing_of = [&](int state) {
    return state < first_start
               ? arcs_[static_cast<size_t>(state)].bearing_rad
               : start_legs[static_cast<size_t>(state - first_start)].out_bearing_rad;
  };
  while (!open.empty()) {
    const int state = open.top().second;
    open.pop();
    if (closed[static_cast<size_t>(state)]) continue;
    closed[static_cast<size_t>(state)] = 1;
    ++result.expanded_states;
    if (state == goal_state) break;
    const double cost = g[static_cast<size_t>(state)];
    const int at = node_of(state);
    const double heading = bearing_of(state);
    for (int a = arc_start_[static_cast<size_t>(at)]; a < arc_start_[static_cast<size_t>(at) + 1];
         ++a) {
      const GraphArc& arc = arcs_[static_cast<size_t>(a)];
      relax(a, cost + TurnAngle(heading, arc.bearing_rad) / w + arc.length_m / v, state,
            heuristic(arc.to));
    }
    const int leg = goal_leg[static_cast<size_t>(at)];
    if (leg >= 0) {
      const EndLegs::Leg& l = goal.legs[static_cast<size_t>(leg)];
      relax(goal_state,
            cost + TurnAngle(heading, l.in_bearing_rad) / w + l.length_m / v +
                final_turn(l.in_bearing_rad),
            state, 0.0);
    }
  }
  if (!closed[static_cast<size_t>(goal_state)]) return result;

  result.found = true;
  result.time_s = g[static_cast<size_t>(goal_state)];
  std::vector<Point2> reversed = {q.goal};
  for (int s = parent[static_cast<size_t>(goal_state)]; s >= 0; s = parent[static_cast<size_t>(s)])
    reversed.push_back(nodes_[static_cast<size_t>(node_of(s))].p);
  reversed.push_back(q.start);
  result.waypoints.assign(reversed.rbegin(), reversed.rend());
  return result;
}

}  // namespace trowel::planner::internal
