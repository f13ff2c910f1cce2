// Plain planar geometry shared by every stage of coverage planning.
//
// Everything here is in the site frame: metres, x east, y north, angles in radians CCW from +x
// (docs/formats.md). The types are plain aggregates so that stages can hand them to each other,
// to the planner and to the CLI by value; the heavy lifting (offsets, booleans, trapezoidal
// decomposition) is done with CGAL behind these types, inside the library's own .cc files, so
// no CGAL header leaks into a user of this library.
#pragma once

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

// Euclidean distance from p to segment ab.
double DistanceToSegment(Point2 p, Point2 a, Point2 b);

// The ring without vertices closer than `tolerance_m` to the previous one or to the line through
// their neighbours. Exact booleans return vertices a few ulps apart where two boundaries nearly
// coincide (a slab edge and the reach grown back onto it); those slivers are not geometry and
// upset later stages. May return fewer than 3 points, when the ring was degenerate.
Ring Simplified(const Ring& ring, double tolerance_m);

// A regular polygon approximating a circle, CCW, with a vertex at angle 0. Circumscribed: every
// edge touches the circle (the polygon contains it); inscribed: every vertex lies on it.
Ring CirclePolygon(Point2 centre, double radius_m, int sides, bool circumscribed);

}  // namespace trowel::coverage
