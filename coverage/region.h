// Where the machine can work: the reachable region and the edge bands left for hand finishing.
//
// A machine centre is admissible when both disc circles lie on the slab and off every obstacle
// grown by its clearance. That depends on heading in general; we use the heading-independent,
// conservative test that the circle enclosing both discs (radius reach = L + R2 about the
// centre) is admissible, so a centre that is admissible can turn in place and travel in any
// direction. The admissible centres are therefore the slab inset by the reach, less every
// obstacle grown by clearance + reach. Growing that set back by the reach gives the reachable
// region, the part of the slab some disc finishes from an admissible pose (exactly so when
// 2L <= 2R2, where turning in place sweeps the whole circle; with a gap between the discs a point
// also needs an admissible centre between L - R2 and L + R2 from it, which moving provides
// except in slivers of admissible centres narrower than the gap). What is left of the
// slab, apart from the obstacles themselves, is edge band: along walls and slab edges, in
// corners, and in each obstacle's clearance ring, for an edger or by hand.
//
// Curves are polygons: circles (round columns, the disc) are circumscribed 32-gons. Obstacles and
// the reach are grown with the same polygon P, so a centre is only ever admissible if the true
// circle fits (never a disc over an obstacle), and growing back by P undoes growing by P exactly
// for convex obstacles: the reachable region's hole around a column is the column's clearance
// outline, with no slivers. The price is that at P's corners the reachable region may lie up to
// reach · (1/cos(π/32) - 1) ≈ 4 mm beyond where a true disc reaches.
#pragma once

#include <vector>

#include "coverage/footprint.h"
#include "coverage/geometry.h"
#include "coverage/site.h"

namespace trowel::coverage {

// Sides of the polygons standing in for the reach circle when growing and shrinking regions.
inline constexpr int kDiscSides = 32;

struct EdgeBand {
  PolygonWithHoles polygon;  // site frame
  double area_m2 = 0.0;
};

struct Reachability {
  // Centres where the circle of radius footprint.reach_m() fits (site frame).
  Region admissible_centres;
  // The union of discs of radius reach about admissible centres, clipped to the slab off the
  // clearance-grown obstacles. Lanes must cover this.
  Region reachable;
  // Obstacles (without clearance) clipped to the pour.
  Region obstacles;
  // Slab that no disc can reach: pour less reachable less obstacles.
  std::vector<EdgeBand> edge_bands;

  double pour_area_m2 = 0.0;  // pour, blockouts excluded
  double reachable_area_m2 = 0.0;
  double obstacle_area_m2 = 0.0;
  double edge_band_area_m2 = 0.0;
};

// Computes the reachable region of a validated site. An empty region (a slab too small for the
// machine) is a result, not an error.
//
// margin_m is the planned clearance: admissible centres keep the reach plus the margin from the
// slab's edges, its blockouts and every clearance-grown obstacle, so a machine on them keeps
// every disc at least margin_m clear, and the reachable region (grown back by the reach alone)
// stops margin_m short of those boundaries. The strip between is edge band. A plan that keeps
// its discs a margin off the edges is then measured against what it may reach, and rounding in
// execution cannot turn a plan that skims an edge into contact.
// @throws std::invalid_argument if the footprint is not valid (Footprint::IsValid) or margin_m
// is negative or not finite.
Reachability ReachableRegion(const Site& site, const Footprint& footprint, double margin_m = 0.0);

// The part of `reachable` (a Reachability's) that a disc finishes from the admissible centres
// `centres`, one piece of that Reachability's admissible_centres, say: the centres grown by the
// reach as ReachableRegion grows them, clipped to `reachable`.
// @throws std::invalid_argument if the footprint is not valid.
Region ReachableFrom(const Region& centres, const Region& reachable, const Footprint& footprint);

// Where the centre of one disc of radius R2 may be with that disc margin_m clear of the slab's
// edges, its blockouts and every obstacle grown by its clearance: the pour inset by R2 + margin_m,
// less each clearance-grown obstacle grown again by R2 + margin_m (grown as ReachableRegion grows
// them). A machine pose whose two disc centres both lie here keeps the planned clearance at that
// heading, though its centre may be off the admissible centres, which keep it at every heading:
// facing along a corridor, the machine drives nearer its end than it could turn there.
// @throws std::invalid_argument as ReachableRegion.
Region DiscCentres(const Site& site, const Footprint& footprint, double margin_m);

// What of `region` lies outside `cut` (exact booleans): the part of a slab left to finish where
// `cut` is finished already.
Region Without(const Region& region, const Region& cut);

// What `region` and `other` share (exact booleans): a zone's piece of a slab.
Region Within(const Region& region, const Region& other);

// The union of polygons that may overlap, as disjoint polygons (exact booleans).
Region Merged(const Region& polygons);

}  // namespace trowel::coverage
