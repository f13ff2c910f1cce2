// Straight-skeleton inset (see internal/cgal_ops.h). One CGAL translation unit.
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_with_holes_2.h>
#include <CGAL/create_offset_polygons_from_polygon_with_holes_2.h>

#include <cmath>

#include "coverage/internal/cgal_ops.h"

namespace trowel::coverage::internal {
namespace {

using Epick = CGAL::Exact_predicates_inexact_constructions_kernel;
using Epeck = CGAL::Exact_predicates_exact_constructions_kernel;

// CGAL 5.5.1 bug #7149: consecutive collinear edges can make the skeleton emit non-simple
// offsets. Drop repeated and collinear vertices before building the skeleton.
CGAL::Polygon_2<Epick> CleanRing(const Ring& ring, bool want_ccw) {
  std::vector<Point2> p;
  for (const Point2& q : ring.points)
    if (p.empty() || p.back().x_m != q.x_m || p.back().y_m != q.y_m) p.push_back(q);
  while (p.size() > 1 && p.front().x_m == p.back().x_m && p.front().y_m == p.back().y_m)
    p.pop_back();
  bool changed = true;
  while (changed && p.size() >= 3) {
    changed = false;
    for (size_t i = 0; i < p.size() && p.size() >= 3; ++i) {
      const Point2 a = p[(i + p.size() - 1) % p.size()], b = p[i], c = p[(i + 1) % p.size()];
      const double cross = (b.x_m - a.x_m) * (c.y_m - a.y_m) - (b.y_m - a.y_m) * (c.x_m - a.x_m);
      const double scale =
          std::hypot(b.x_m - a.x_m, b.y_m - a.y_m) * std::hypot(c.x_m - b.x_m, c.y_m - b.y_m);
      if (std::fabs(cross) <= 1e-12 * scale) {
        p.erase(p.begin() + static_cast<long>(i));
        changed = true;
      }
    }
  }
  CGAL::Polygon_2<Epick> out;
  for (const Point2& q : p) out.push_back(Epick::Point_2(q.x_m, q.y_m));
  // Orientation from the signed area: Polygon_set_2 returns relatively simple rings (touching
  // themselves at a vertex), on which is_counterclockwise_oriented() may answer wrongly.
  if (out.size() >= 3 && (out.area() > 0) != want_ccw) out.reverse_orientation();
  return out;
}

Ring ToRing(const CGAL::Polygon_2<Epeck>& polygon) {
  Ring ring;
  for (auto v = polygon.vertices_begin(); v != polygon.vertices_end(); ++v)
    ring.points.push_back({CGAL::to_double(v->x()), CGAL::to_double(v->y())});
  return ring;
}

}  // namespace

Region Inset(const PolygonWithHoles& polygon, double distance_m) {
  CGAL::Polygon_with_holes_2<Epick> input(CleanRing(polygon.outer, true));
  for (const Ring& hole : polygon.holes) {
    auto h = CleanRing(hole, false);
    if (h.size() >= 3) input.add_hole(h);
  }
  if (input.outer_boundary().size() < 3) return {};
  // Retry with a hair more distance when the skeleton returns a non-simple ring (#7149, #7399).
  for (int attempt = 0; attempt < 4; ++attempt) {
    const double d = distance_m * (1.0 + 1e-9 * attempt * attempt);
    const auto offsets =
        CGAL::create_interior_skeleton_and_offset_polygons_with_holes_2(d, input, Epeck());
    bool simple = true;
    Region out;
    for (const auto& pwh : offsets) {
      simple = simple && pwh->outer_boundary().is_simple();
      PolygonWithHoles result;
      result.outer = Simplified(ToRing(pwh->outer_boundary()), 1e-9);
      for (auto h = pwh->holes_begin(); h != pwh->holes_end(); ++h) {
        simple = simple && h->is_simple();
        Ring hole = Simplified(ToRing(*h), 1e-9);
        if (hole.points.size() >= 3) result.holes.push_back(hole);
      }
      if (result.outer.points.size() < 3) continue;
      Orient(&result);
      out.push_back(result);
    }
    if (simple) return out;
  }
  throw InsetFailed("coverage: straight-skeleton inset produced a non-simple ring");
}

}  // namespace trowel::coverage::internal
