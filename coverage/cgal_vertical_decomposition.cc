// Trapezoidal decomposition (see internal/cgal_ops.h). One CGAL translation unit; Epeck, since
// the walls' end points are constructed on the region's edges.
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_vertical_decomposition_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <algorithm>
#include <iterator>
#include <list>

#include "coverage/internal/cgal_epeck.h"
#include "coverage/internal/cgal_ops.h"

namespace trowel::coverage::internal {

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
