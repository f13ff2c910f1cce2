#include "coverage/region.h"

#include <stdexcept>

#include "coverage/internal/cgal_ops.h"

namespace trowel::coverage {
namespace {

// Below this an edge band is a boolean sliver, not slab (a square millimetre).
constexpr double kNoArea_m2 = 1e-6;

// The obstacle grown by `distance_m`, conservatively (the grown shape contains the true offset).
Region Grown(const Obstacle& obstacle, double distance_m) {
  if (distance_m <= 0.0) return {ObstacleShape(obstacle)};
  if (obstacle.is_circle()) {
    PolygonWithHoles circle;
    circle.outer =
        CirclePolygon(obstacle.centre, obstacle.radius_m + distance_m, kCircleSides, true);
    return {circle};
  }
  return internal::MinkowskiSum({obstacle.polygon},
                                CirclePolygon({0.0, 0.0}, distance_m, kDiscSides, true));
}

}  // namespace

Reachability ReachableRegion(const Site& site, const Footprint& footprint) {
  std::string error;
  if (!footprint.IsValid(&error)) throw std::invalid_argument("ReachableRegion: " + error);
  const double reach = footprint.reach_m();
  const Region pour = {site.pour};

  Region shapes, keep_out, centre_keep_out;
  for (const Obstacle& obstacle : site.obstacles) {
    shapes.push_back(ObstacleShape(obstacle));
    for (const auto& p : Grown(obstacle, obstacle.clearance_m)) keep_out.push_back(p);
    for (const auto& p : Grown(obstacle, obstacle.clearance_m + reach))
      centre_keep_out.push_back(p);
  }

  Reachability out;
  out.obstacles = shapes.empty() ? Region{} : internal::Intersection(internal::Union(shapes), pour);
  const Region free = internal::Difference(pour, internal::Union(keep_out));
  out.admissible_centres =
      internal::Difference(internal::Inset(site.pour, reach), internal::Union(centre_keep_out));
  if (!out.admissible_centres.empty()) {
    const Region grown_back = internal::MinkowskiSum(
        out.admissible_centres, CirclePolygon({0.0, 0.0}, reach, kDiscSides, true));
    out.reachable = internal::Intersection(grown_back, free);
  }
  Region finished = out.reachable;
  finished.insert(finished.end(), out.obstacles.begin(), out.obstacles.end());
  const Region bands = internal::Difference(pour, finished);
  for (const PolygonWithHoles& band : bands) {
    // Where the grown-back reach meets the slab edge exactly, booleans leave zero-area slivers.
    if (Area(band) > kNoArea_m2) out.edge_bands.push_back({band, Area(band)});
  }

  out.pour_area_m2 = Area(site.pour);
  out.reachable_area_m2 = internal::ExactArea(out.reachable);
  out.obstacle_area_m2 = internal::ExactArea(out.obstacles);
  out.edge_band_area_m2 = internal::ExactArea(bands);
  return out;
}

}  // namespace trowel::coverage
