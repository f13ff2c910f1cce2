// Exact boolean operations and Minkowski sums (see internal/cgal_ops.h). One CGAL translation
// unit. Epeck throughout: Polygon_set_2 with Epick aborts at run time (docs/development.md).
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>
#include <CGAL/minkowski_sum_2.h>

#include <iterator>
#include <list>

#include "coverage/internal/cgal_epeck.h"
#include "coverage/internal/cgal_ops.h"

namespace trowel::coverage::internal {
namespace {

using PolygonSet = CGAL::Polygon_set_2<Kernel>;
using internal::ToCgal;  // the ring overload, beside the one below

// Vertices this close (a nanometre) are one; see Simplified in geometry.h.
constexpr double kSliver_m = 1e-9;

PolygonHoles ToCgal(const PolygonWithHoles& polygon) {
  PolygonHoles out(ToCgal(polygon.outer, true));
  for (const Ring& hole : polygon.holes) {
    Polygon h = ToCgal(hole, false);
    if (h.size() >= 3) out.add_hole(h);
  }
  return out;
}

Ring ToRing(const Polygon& polygon) {
  Ring ring;
  ring.points.reserve(polygon.size());
  for (auto v = polygon.vertices_begin(); v != polygon.vertices_end(); ++v)
    ring.points.push_back({CGAL::to_double(v->x()), CGAL::to_double(v->y())});
  return ring;
}

PolygonSet ToSet(const Region& region) {
  std::vector<PolygonHoles> polygons;
  for (const PolygonWithHoles& p : region) {
    PolygonHoles q = ToCgal(p);
    if (q.outer_boundary().size() >= 3) polygons.push_back(q);
  }
  PolygonSet set;
  if (!polygons.empty()) set.join(polygons.begin(), polygons.end());
  return set;
}

Region FromSet(const PolygonSet& set) {
  std::list<PolygonHoles> polygons;
  set.polygons_with_holes(std::back_inserter(polygons));
  Region out;
  for (const PolygonHoles& p : polygons) {
    PolygonWithHoles q;
    q.outer = Simplified(ToRing(p.outer_boundary()), kSliver_m);
    if (q.outer.points.size() < 3) continue;
    for (auto h = p.holes_begin(); h != p.holes_end(); ++h) {
      Ring hole = Simplified(ToRing(*h), kSliver_m);
      if (hole.points.size() >= 3) q.holes.push_back(hole);
    }
    Orient(&q);
    out.push_back(q);
  }
  return out;
}

}  // namespace

Region Union(const Region& region) { return FromSet(ToSet(region)); }

Region Union(const std::vector<Region>& regions) {
  Region all;
  for (const Region& r : regions) all.insert(all.end(), r.begin(), r.end());
  return Union(all);
}

Region Difference(const Region& a, const Region& b) {
  PolygonSet set = ToSet(a);
  if (!b.empty()) set.difference(ToSet(b));
  return FromSet(set);
}

Region Intersection(const Region& a, const Region& b) {
  PolygonSet set = ToSet(a);
  set.intersection(ToSet(b));
  return FromSet(set);
}

Region MinkowskiSum(const Region& region, const Ring& kernel_polygon) {
  const Polygon kernel = ToCgal(kernel_polygon, true);
  std::vector<PolygonHoles> sums;
  for (const PolygonWithHoles& p : region) {
    const PolygonHoles q = ToCgal(p);
    if (q.outer_boundary().size() < 3) continue;
    sums.push_back(CGAL::minkowski_sum_2(q, kernel));
  }
  PolygonSet set;
  if (!sums.empty()) set.join(sums.begin(), sums.end());
  return FromSet(set);
}

double ExactArea(const Region& region) {
  Kernel::FT total = 0;
  for (const PolygonWithHoles& p : region) {
    const PolygonHoles q = ToCgal(p);
    total += q.outer_boundary().area();
    for (auto h = q.holes_begin(); h != q.holes_end(); ++h) total += h->area();  // CW: negative
  }
  return CGAL::to_double(total);
}

}  // namespace trowel::coverage::internal
