// Internal to the CGAL translation units of trowel_coverage that work in the exact kernel
// (cgal_booleans.cc, cgal_vertical_decomposition.cc): the kernel, its polygon types and the
// conversion from our rings. Includes CGAL: never include it from a non-CGAL file.
#pragma once

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include "coverage/geometry.h"

namespace trowel::coverage::internal {

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using Polygon = CGAL::Polygon_2<Kernel>;
using PolygonHoles = CGAL::Polygon_with_holes_2<Kernel>;

// A ring as a CGAL polygon with repeated vertices dropped, oriented CCW (want_ccw) or CW.
inline Polygon ToCgal(const Ring& ring, bool want_ccw) {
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

}  // namespace trowel::coverage::internal
