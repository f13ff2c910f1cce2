#include "coverage/region.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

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

// Everything within radius_m of segment ab, and a little more: the convex hull of the
// circumscribed disc polygon placed at both ends.
PolygonWithHoles Capsule(Point2 a, Point2 b, double radius_m) {
  std::vector<Point2> points;
  for (const Point2& q : CirclePolygon({0.0, 0.0}, radius_m, kDiscSides, true).points) {
    points.push_back({a.x_m + q.x_m, a.y_m + q.y_m});
    points.push_back({b.x_m + q.x_m, b.y_m + q.y_m});
  }
  std::sort(points.begin(), points.end(),
            [](Point2 p, Point2 q) { return p.x_m < q.x_m || (p.x_m == q.x_m && p.y_m < q.y_m); });
  auto cross = [](Point2 o, Point2 p, Point2 q) {
    return (p.x_m - o.x_m) * (q.y_m - o.y_m) - (p.y_m - o.y_m) * (q.x_m - o.x_m);
  };
  // Andrew's monotone chain: the lower hull left to right, then the upper right to left (CCW).
  std::vector<Point2> hull;
  for (int pass = 0; pass < 2; ++pass) {
    const size_t floor = hull.size();
    for (size_t i = 0; i < points.size(); ++i) {
      const Point2 p = pass == 0 ? points[i] : points[points.size() - 1 - i];
      while (hull.size() >= floor + 2 && cross(hull[hull.size() - 2], hull.back(), p) <= 0.0)
        hull.pop_back();
      hull.push_back(p);
    }
    hull.pop_back();  // the other chain starts with it
  }
  PolygonWithHoles capsule;
  capsule.outer.points = hull;
  return capsule;
}

// Machine centres on the pour at least `reach` from its boundary. The straight skeleton gives
// them with mitred corners (internal::Inset). On an outline where CGAL's skeleton keeps
// returning a non-simple ring (fuzzing found one: a narrow neck between reflex corners), the
// pour less a capsule round each boundary edge gives the same set with rounded corners, which is
// a little larger at reflex corners and likewise never nearer than reach to the boundary.
Region CentreRegion(const PolygonWithHoles& pour, double reach) {
  try {
    return internal::Inset(pour, reach);
  } catch (const internal::InsetFailed&) {
  }
  Region capsules;
  auto add = [&](const Ring& ring) {
    const auto& p = ring.points;
    for (size_t i = 0; i < p.size(); ++i)
      capsules.push_back(Capsule(p[i], p[(i + 1) % p.size()], reach));
  };
  add(pour.outer);
  for (const Ring& hole : pour.holes) add(hole);
  return internal::Difference({pour}, internal::Union(capsules));
}

// Centres of a circle of radius `distance_m` that clears the pour's edge and every obstacle grown
// by its clearance: the pour inset by it, less each clearance-grown obstacle grown again by it.
Region CentresClear(const Site& site, double distance_m) {
  Region keep_out;
  for (const Obstacle& obstacle : site.obstacles)
    for (const auto& p : Grown(obstacle, obstacle.clearance_m + distance_m)) keep_out.push_back(p);
  return internal::Difference(CentreRegion(site.pour, distance_m), internal::Union(keep_out));
}

}  // namespace

Reachability ReachableRegion(const Site& site, const Footprint& footprint, double margin_m) {
  std::string error;
  if (!footprint.IsValid(&error)) throw std::invalid_argument("ReachableRegion: " + error);
  if (!std::isfinite(margin_m) || margin_m < 0.0)
    throw std::invalid_argument("ReachableRegion: margin_m must be a non-negative number");
  const double reach = footprint.reach_m();
  const Region pour = {site.pour};

  Region shapes, keep_out;
  for (const Obstacle& obstacle : site.obstacles) {
    shapes.push_back(ObstacleShape(obstacle));
    for (const auto& p : Grown(obstacle, obstacle.clearance_m)) keep_out.push_back(p);
  }

  Reachability out;
  out.obstacles = shapes.empty() ? Region{} : internal::Intersection(internal::Union(shapes), pour);
  const Region free = internal::Difference(pour, internal::Union(keep_out));
  out.admissible_centres = CentresClear(site, reach + margin_m);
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

Region DiscCentres(const Site& site, const Footprint& footprint, double margin_m) {
  std::string error;
  if (!footprint.IsValid(&error)) throw std::invalid_argument("DiscCentres: " + error);
  if (!std::isfinite(margin_m) || margin_m < 0.0)
    throw std::invalid_argument("DiscCentres: margin_m must be a non-negative number");
  return CentresClear(site, footprint.disc_radius_m + margin_m);
}

Region ReachableFrom(const Region& centres, const Region& reachable, const Footprint& footprint) {
  std::string error;
  if (!footprint.IsValid(&error)) throw std::invalid_argument("ReachableFrom: " + error);
  if (centres.empty() || reachable.empty()) return {};
  const Region grown = internal::MinkowskiSum(
      centres, CirclePolygon({0.0, 0.0}, footprint.reach_m(), kDiscSides, true));
  return internal::Intersection(grown, reachable);
}

Region Without(const Region& region, const Region& cut) {
  if (region.empty() || cut.empty()) return region;
  return internal::Difference(region, cut);
}

Region Within(const Region& region, const Region& other) {
  if (region.empty() || other.empty()) return {};
  return internal::Intersection(region, other);
}

Region Merged(const Region& polygons) { return internal::Union(polygons); }

}  // namespace trowel::coverage
