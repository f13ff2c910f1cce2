// Plain planar geometry shared by every stage of coverage planning.
//
// Everything here is in the site frame: metres, x east, y north, angles in radians CCW from +x
// (docs/formats.md). The types are plain aggregates so that stages can hand them to each other,
// to the planner and to the CLI by value; the heavy lifting (offsets, booleans, trapezoidal
// decomposition) is done with CGAL behind these types, inside the library's own .cc files, so
// no CGAL header leaks into a user of this library.
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace trowel::coverage {

struct Point2 {
  double x_m = 0.0;
  double y_m = 0.0;
};

// A closed ring stored open: the last point joins the first and is not repeated. Outer rings
// run counter-clockwise and holes clockwise wherever this library produces them.
struct Ring {
  std::vector<Point2> points;
};

// An outer ring with holes (blockouts, columns...), holes strictly inside the outer ring.
struct PolygonWithHoles {
  Ring outer;
  std::vector<Ring> holes;
};

// A planar region: disjoint polygons with holes (e.g. a slab split in two by a wall of columns).
using Region = std::vector<PolygonWithHoles>;

// A machine pose in the site frame; heading CCW from +x (the body's forward axis).
struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
};

// Twice the signed area would lose the unit; this is the signed area: > 0 for CCW rings.
double SignedArea(const Ring& ring);
// Outer area less the holes' areas, whatever the orientations.
double Area(const PolygonWithHoles& polygon);
double Area(const Region& region);

// Even-odd point-in-ring test; points on the boundary may go either way.
bool Contains(const Ring& ring, Point2 p);
// Inside the outer ring and in no hole.
bool Contains(const PolygonWithHoles& polygon, Point2 p);
bool Contains(const Region& region, Point2 p);

// Rotation about the origin by angle_rad (CCW).
Point2 Rotate(Point2 p, double angle_rad);
Ring Rotate(const Ring& ring, double angle_rad);
PolygonWithHoles Rotate(const PolygonWithHoles& polygon, double angle_rad);
Region Rotate(const Region& region, double angle_rad);

// Orientation as this library produces it: outer CCW, holes CW.
void Orient(PolygonWithHoles* polygon);

struct Box2 {
  double min_x_m = 0.0, min_y_m = 0.0, max_x_m = 0.0, max_y_m = 0.0;
  bool empty = true;
};
Box2 Bounds(const Region& region);
Box2 Bounds(const Ring& ring);

// Where the vertical line x = x_m crosses the region's rings, as sorted [low, high] intervals of
// y inside the region (even-odd over all rings of all polygons).
std::vector<std::pair<double, double>> VerticalSlice(const Region& region, double x_m);
std::vector<std::pair<double, double>> VerticalSlice(const Ring& ring, double x_m);

// An angle wrapped to (−π, π]: the same heading, as the signed turn from 0 of least size
// (an odd multiple of π gives +π).
double WrapAngle(double angle_rad);

// Euclidean distance from p to segment ab. With sqrt, not hypot: coordinates are metres on a
// slab, far from overflow, and hypot's care costs a fifth of a plan's time in the route
// planner's clearance tests; inline for the same reason.
inline double DistanceToSegment(Point2 p, Point2 a, Point2 b) {
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
  const double length2 = dx * dx + dy * dy;
  double t = 0.0;
  if (length2 > 0.0)
    t = std::clamp(((p.x_m - a.x_m) * dx + (p.y_m - a.y_m) * dy) / length2, 0.0, 1.0);
  const double ex = p.x_m - (a.x_m + t * dx), ey = p.y_m - (a.y_m + t * dy);
  return std::sqrt(ex * ex + ey * ey);
}

// Least distance between segments ab and cd: 0 when they cross properly, else the least
// distance from an end of one to the other (the closest pair of two disjoint segments always
// includes an end).
inline double DistanceBetweenSegments(Point2 a, Point2 b, Point2 c, Point2 d) {
  // Twice the signed area of triangle o, p, q: > 0 when q is left of o -> p.
  auto orient = [](Point2 o, Point2 p, Point2 q) {
    return (p.x_m - o.x_m) * (q.y_m - o.y_m) - (p.y_m - o.y_m) * (q.x_m - o.x_m);
  };
  const double o1 = orient(a, b, c), o2 = orient(a, b, d);
  const double o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (((o1 < 0.0 && o2 > 0.0) || (o1 > 0.0 && o2 < 0.0)) &&
      ((o3 < 0.0 && o4 > 0.0) || (o3 > 0.0 && o4 < 0.0)))
    return 0.0;
  return std::min({DistanceToSegment(c, a, b), DistanceToSegment(d, a, b),
                   DistanceToSegment(a, c, d), DistanceToSegment(b, c, d)});
}

// The ring without vertices closer than `tolerance_m` to the previous one or to the line through
// their neighbours. Exact booleans return vertices a few ulps apart where two boundaries nearly
// coincide (a slab edge and the reach grown back onto it); those slivers are not geometry and
// upset later stages. May return fewer than 3 points, when the ring was degenerate.
Ring Simplified(const Ring& ring, double tolerance_m);

// A regular polygon approximating a circle, CCW, with a vertex at angle 0. Circumscribed: every
// edge touches the circle (the polygon contains it); inscribed: every vertex lies on it.
Ring CirclePolygon(Point2 centre, double radius_m, int sides, bool circumscribed);

}  // namespace trowel::coverage
