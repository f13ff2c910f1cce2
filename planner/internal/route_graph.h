// The geometry behind routes.h, in plain types: exact clearance tests against the admissible
// region's boundary, and the tangent visibility graph with its A* search over
// (corner, incoming direction) states. No OMPL here; ompl_routes.cc wraps these as OMPL's
// motion validator and planner. Internal to trowel_planner.
#pragma once

#include <optional>
#include <vector>

#include "coverage/geometry.h"

namespace trowel::planner::internal {

using coverage::Point2;

// Smallest clearance any test uses: margin 0 means this, so that legs never touch the boundary.
inline constexpr double kMinClearance_m = 1e-6;
// How far outside the region a start or goal may lie and still be taken as on its boundary.
// The machine's simulated pose drifts by micrometres where it turns in place at an end on the
// boundary (a pass that ended so stood 3.7 µm outside, and the next pass found no route from
// it); 0.1 mm covers that and stays a hundredth of the least planned clearance (10 mm).
inline constexpr double kEndpointTolerance_m = 1e-4;

// How much closer to the boundary than its own end point a leg may come (see EndThreshold).
inline constexpr double kEndSlack_m = 1e-5;

// The clearance a leg from or to point p must keep: the margin clearance_m when p has it, else
// p's own clearance less kEndSlack_m, but at least kMinClearance_m; then a hair less (relative
// 1e-9) so that rounding never rejects a leg for touching the clearance its own end point has.
// So a leg never comes meaningfully closer to the boundary than its end already is, and an end
// on the boundary (within 10 µm: a lane end, a perimeter-run corner) may leave along it,
// even from a corner. The motion validator and the graph search both use this.
class BoundaryIndex;
double EndThreshold(const BoundaryIndex& index, double clearance_m, Point2 p);

struct BoundaryEdge {
  Point2 a, b;         // interior of the region on the left of a -> b
  int prev = -1;       // the edge ending at a (same ring)
  int next = -1;       // the edge starting at b
  int component = -1;  // index of the polygon in the region
};

// The region's boundary edges with a uniform grid over them. Every test is closed-form
// (point-segment and segment-segment distances in double precision, no sampling); thresholds
// are at least kMinClearance_m, far above the rounding of coordinates of tens of metres.
class BoundaryIndex {
 public:
  // max_clearance_m bounds the thresholds SegmentClear accepts (it sizes the grid's padding).
  BoundaryIndex(const coverage::Region& region, double max_clearance_m);

  // Distance from p to the nearest boundary edge (inside or outside).
  double Clearance(Point2 p) const;
  bool Inside(Point2 p) const;
  // Index of the polygon of the region containing p, or -1.
  int ComponentOf(Point2 p) const;
  // True iff every point of segment ab is at distance >= threshold_m from every boundary edge.
  // With a inside the region (and threshold_m > 0) that means the whole segment is inside.
  // threshold_m must be in (0, max_clearance_m].
  bool SegmentClear(Point2 a, Point2 b, double threshold_m) const;

  // A point inside the region within a few µm of p with clearance >= kMinClearance_m, for ends
  // that lie on the boundary (to kEndpointTolerance_m); p itself when it is clear already;
  // nullopt when p is outside by more than the tolerance or no such point is found.
  std::optional<Point2> InteriorPointNear(Point2 p) const;

  const std::vector<BoundaryEdge>& edges() const { return edges_; }
  const coverage::Region& region() const { return region_; }
  coverage::Box2 bounds() const { return bounds_; }
  double max_clearance_m() const { return max_clearance_m_; }

 private:
  coverage::Region region_;  // oriented: outer rings CCW, holes CW
  std::vector<BoundaryEdge> edges_;
  coverage::Box2 bounds_;
  double max_clearance_m_ = 0.0;
  // Grid: cell (ix, iy) holds the edges whose bounding box, grown by max_clearance_m, meets it.
  double origin_x_ = 0.0, origin_y_ = 0.0, cell_m_ = 1.0;
  int nx_ = 0, ny_ = 0;
  std::vector<int> cell_start_;  // CSR offsets, nx_ * ny_ + 1
  std::vector<int> cell_edges_;
};

struct GraphNode {
  Point2 p;        // the corner moved off the boundary by the clearance (mitred)
  Point2 vertex;   // the reflex vertex of the region it stands for
  Point2 to_prev;  // vertex -> previous vertex of its ring
  Point2 to_next;  // vertex -> next vertex
  int component = -1;
};

struct GraphArc {
  int to = -1;
  double length_m = 0.0;
  double bearing_rad = 0.0;  // heading driving along the arc
};

struct RouteQuery {
  Point2 start;
  double start_heading_rad = 0.0;
  Point2 goal;
  std::optional<double> goal_heading_rad;  // the final turn counts only when set
  // Leg clearances at the two ends: min(clearance, the end's own clearance).
  double start_threshold_m = 0.0;
  double goal_threshold_m = 0.0;
  double speed_mps = 1.0;
  double yaw_rate_radps = 1.0;
};

// How one end of a query joins the graph: the nodes it sees by a clear leg (see Search). They
// depend on the end alone, so a caller asking many routes between the same ends works them out
// once (RouteTimes).
struct EndLegs {
  struct Leg {
    int node = -1;
    double length_m = 0.0;
    double out_bearing_rad = 0.0;  // driving from the end to the node
    double in_bearing_rad = 0.0;   // driving from the node to the end
  };
  Point2 end;
  double threshold_m = 0.0;
  int component = -1;
  std::vector<Leg> legs;
};

struct RouteSearchResult {
  bool found = false;
  std::vector<Point2> waypoints;  // start and goal included
  double time_s = 0.0;
  int expanded_states = 0;
};

// The tangent visibility graph of the region eroded by `clearance_m`: nodes at the region's
// reflex vertices, moved off the boundary along their bisector to the mitred offset corner
// (distance clearance_m from both edge lines), kept when their clearance is at least
// clearance_m; arcs between nodes whose connecting line is tangent to the region at both ends
// (both neighbours of each vertex on one side) and clear by clearance_m. Paths that bend
// anywhere else can be shortened without adding turn, so they are never optimal.
class RouteGraph {
 public:
  RouteGraph(const coverage::Region& region, double clearance_m);

  // A* over (node, incoming arc) states with turn costs; heuristic: straight-line distance to
  // the goal at v_max (consistent). Exact for the graph. Deterministic.
  RouteSearchResult Search(const RouteQuery& query) const;
  // The same search with the ends' legs given (LegsOf(query.start, query.start_threshold_m)
  // and LegsOf(query.goal, query.goal_threshold_m)).
  RouteSearchResult Search(const RouteQuery& query, const EndLegs& start,
                           const EndLegs& goal) const;
  // The legs joining `end` to the graph, keeping threshold_m (the end's EndThreshold).
  EndLegs LegsOf(Point2 end, double threshold_m) const;

  const BoundaryIndex& index() const { return index_; }
  double clearance_m() const { return clearance_m_; }
  const std::vector<GraphNode>& nodes() const { return nodes_; }
  int arc_count() const { return static_cast<int>(arcs_.size()); }

 private:
  // The route when it is a turn in place or a clear straight leg (optimal then), else nullopt.
  std::optional<RouteSearchResult> Straight(const RouteQuery& query) const;
  // The A* over the graph, for a query Straight does not answer.
  RouteSearchResult SearchGraph(const RouteQuery& query, const EndLegs& start,
                                const EndLegs& goal) const;
  // Whether the line through node i with direction d is tangent to the region at its vertex.
  bool Tangent(int node, Point2 d) const;

  BoundaryIndex index_;
  double clearance_m_ = 0.0;
  std::vector<GraphNode> nodes_;
  std::vector<int> arc_start_;  // CSR offsets into arcs_, nodes_.size() + 1
  std::vector<GraphArc> arcs_;
};

}  // namespace trowel::planner::internal
