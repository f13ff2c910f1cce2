// Trapezoidal decomposition (see internal/cgal_ops.h). One CGAL translation unit; Epeck, since
// the walls' end points are constructed on the region's edges.
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_vertical_decomposition_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <algorithm>
#include <iterator>
#include <list>

#include "coverage/internal/cgal_ops.h"

namespace trowel::coverage::internal {
namespace {

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using Polygon = CGAL::Polygon_2<Kernel>;
using PolygonHoles = CGAL::Polygon_with_holes_2<Kernel>;

Polygon ToCgal(const Ring& ring, bool want_ccw) {
  Polygon out;
  for (const Point2& p : ring.points) {
    const Kernel::Point_2 q(p.x_m, p.y_m);
    if (out.size() > 0 && (out.container().back() == q)) continue;
    out.push_back(q);
  }
  while (out.size() > 1 && out.container().front() == out.container().back())
    out.container().pop_back();
  // Orientation from the signed area: Polygon_set_2 returns relatively simple rings (touching
  // themselves at a vertex), on which is_counterclockwise_oriented() may answer wrongly.
  if (out.size() >= 3 && (out.area() > 0) != want_ccw) out.reverse_orientation();
  return out;
}

}  // namespace

std::vector<Ring> VerticalDecomposition(const Region& region) {
  CGAL::Polygon_vertical_decomposition_2<Kernel> decompose;
  std::vector<Ring> faces;
  for (const PolygonWithHoles& p : region) {
    PolygonHoles input(ToCgal(p.outer, true));
    if (input.outer_boundary().size() < 3) continue;
    for (const Ring& hole : p.holes) {
      Polygon h = ToCgal(hole, false);
      if (h.size() >= 3) input.add_hole(h);
    }
    std::list<Polygon> parts;
    decompose(input, std::back_inserter(parts));
    for (const Polygon& part : parts) {
      Ring ring;
      for (auto v = part.vertices_begin(); v != part.vertices_end(); ++v)
        ring.points.push_back({CGAL::to_double(v->x()), CGAL::to_double(v->y())});
      if (SignedArea(ring) < 0.0) std::reverse(ring.points.begin(), ring.points.end());
      faces.push_back(ring);
    }
  }
  return faces;
}

}  // namespace trowel::coverage::internal
