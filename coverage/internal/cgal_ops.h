// Internal to trowel_coverage: the few CGAL operations the pipeline needs, on our plain types.
//
// Each group is implemented in its own translation unit (cgal_inset.cc, cgal_booleans.cc,
// cgal_vertical_decomposition.cc) so the expensive CGAL compiles run in parallel and rarely
// rebuild, and so CGAL's kernels, -frounding-math and boost types stay out of everything else.
// Not installed, not for use outside coverage/.
#pragma once

#include <stdexcept>
#include <vector>

#include "coverage/geometry.h"

namespace trowel::coverage::internal {

// cgal_inset.cc -------------------------------------------------------------------------------
// The part of `polygon` at least `distance_m` from its boundary (outer ring and holes), by the
// straight skeleton (Epick skeleton, Epeck offset). Corners at reflex vertices come out mitred
// rather than rounded, which only ever removes area: the inset is exact or conservative.
// Works around CGAL 5.5.1 bug #7149 (see docs/development.md).
// @throws InsetFailed when the skeleton keeps returning a non-simple ring (see ErodedByDisc).
Region Inset(const PolygonWithHoles& polygon, double distance_m);
struct InsetFailed : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// cgal_booleans.cc ----------------------------------------------------------------------------
// Exact (Epeck) regularised boolean operations; results outer-CCW, holes-CW.
Region Union(const Region& region);
Region Union(const std::vector<Region>& regions);
Region Difference(const Region& a, const Region& b);
Region Intersection(const Region& a, const Region& b);
// Minkowski sum of each polygon with a polygon centred at the origin (a disc's approximation),
// then their union.
Region MinkowskiSum(const Region& region, const Ring& kernel_polygon);
// Area computed with exact arithmetic.
double ExactArea(const Region& region);

// cgal_vertical_decomposition.cc --------------------------------------------------------------
// Trapezoidal (vertical) decomposition: walls run vertically from every vertex to the boundary
// above and below it. Every face is convex with vertical left/right sides (possibly of zero
// length). Returns each face's CCW ring.
std::vector<Ring> VerticalDecomposition(const Region& region);

}  // namespace trowel::coverage::internal
