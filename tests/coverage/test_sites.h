// Sites and geometric checks shared by the coverage tests: analytic shapes, the maps/ files and
// seeded random pours with blockouts and columns.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "coverage/geometry.h"
#include "coverage/site.h"
#include "tests/support/run_trowel.h"

namespace trowel::coverage::testing {

inline Ring Rectangle(double x0, double y0, double x1, double y1) {
  return Ring{{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
}

inline Site SiteFromOuter(const Ring& outer) {
  Site site;
  site.pour.outer = outer;
  Orient(&site.pour);
  return site;
}

// The L of the decomposition tests: a 40 x 12 m arm and a 16 x 18 m arm meeting at (16, 12).
inline Site LShape() {
  return SiteFromOuter(Ring{{{0, 0}, {40, 0}, {40, 12}, {16, 12}, {16, 30}, {0, 30}}});
}

// Two 10 x 10 m rooms joined by a doorway 1 m wide, narrower than the reference machine, with
// the entry in the left room.
inline Site TwoRoomsAndANarrowDoorway() {
  Site site = SiteFromOuter(Ring{{{0, 0},
                                  {10, 0},
                                  {10, 4.5},
                                  {14, 4.5},
                                  {14, 0},
                                  {24, 0},
                                  {24, 10},
                                  {14, 10},
                                  {14, 5.5},
                                  {10, 5.5},
                                  {10, 10},
                                  {0, 10}}});
  site.entry = Pose2{2.0, 2.0, 0.0};
  return site;
}

// A strip length x width whose long side runs at angle_rad from (x0, y0).
inline Site Strip(double length_m, double width_m, double angle_rad) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  Ring ring;
  for (auto [a, b] : {std::pair{0.0, 0.0}, {length_m, 0.0}, {length_m, width_m}, {0.0, width_m}})
    ring.points.push_back({3.0 + a * c - b * s, -2.0 + a * s + b * c});
  return SiteFromOuter(ring);
}

inline const std::vector<std::string>& MapNames() {
  static const std::vector<std::string> names = {"rectangle",   "warehouse_bay", "l_shape",
                                                 "curved_edge", "narrow_strip",  "deck_with_holes"};
  return names;
}

inline Site LoadMap(const std::string& name) {
  std::string error;
  auto site = ReadSiteFile(trowel::testing::SourcePath("maps/" + name + ".geojson"), &error);
  if (!site) throw std::runtime_error(error);
  return *site;
}

// A random star-shaped pour (simple by construction) with blockouts and columns that fit,
// from a fixed seed. Sizes are those of real pours: 15-40 m across, columns 0.3-0.6 m.
inline Site RandomSite(unsigned seed) {
  std::mt19937 rng(seed);
  auto uniform = [&](double a, double b) {
    return std::uniform_real_distribution<double>(a, b)(rng);
  };
  while (true) {
    Site site;
    site.name = "random " + std::to_string(seed);
    const int n = std::uniform_int_distribution<int>(5, 14)(rng);
    const double radius = uniform(9.0, 20.0);
    std::vector<double> angles;
    for (int i = 0; i < n; ++i) angles.push_back(2 * M_PI * (i + uniform(0.1, 0.9)) / n);
    for (double a : angles) {
      const double r = radius * uniform(0.6, 1.0);
      site.pour.outer.points.push_back({r * std::cos(a), r * std::sin(a)});
    }
    // Keep-outs already placed, as (centre, radius) discs, so nothing overlaps.
    std::vector<std::pair<Point2, double>> placed;
    auto fits = [&](Point2 c, double r) {
      if (!Contains(site.pour.outer, c)) return false;
      for (size_t i = 0; i < site.pour.outer.points.size(); ++i)
        if (DistanceToSegment(c, site.pour.outer.points[i],
                              site.pour.outer.points[(i + 1) % site.pour.outer.points.size()]) <
            r + 1.0)
          return false;
      for (const auto& [q, rq] : placed)
        if (std::hypot(c.x_m - q.x_m, c.y_m - q.y_m) < r + rq + 1.0) return false;
      return true;
    };
    const int blockouts = std::uniform_int_distribution<int>(0, 2)(rng);
    for (int k = 0, tries = 0; k < blockouts && tries < 50; ++tries) {
      const Point2 c{uniform(-radius, radius), uniform(-radius, radius)};
      const double w = uniform(1.0, 3.0), h = uniform(1.0, 3.0), t = uniform(0, M_PI);
      if (!fits(c, std::hypot(w, h) / 2)) continue;
      Ring hole;
      for (auto [a, b] :
           {std::pair{-w / 2, -h / 2}, {w / 2, -h / 2}, {w / 2, h / 2}, {-w / 2, h / 2}})
        hole.points.push_back(
            {c.x_m + a * std::cos(t) - b * std::sin(t), c.y_m + a * std::sin(t) + b * std::cos(t)});
      site.pour.holes.push_back(hole);
      placed.push_back({c, std::hypot(w, h) / 2});
      ++k;
    }
    const int columns = std::uniform_int_distribution<int>(0, 5)(rng);
    for (int k = 0, tries = 0; k < columns && tries < 100; ++tries) {
      const Point2 c{uniform(-radius, radius), uniform(-radius, radius)};
      const double size = uniform(0.3, 0.6), clearance = uniform(0.0, 0.4);
      if (!fits(c, size + clearance)) continue;
      Obstacle o;
      o.name = "column " + std::to_string(k);
      o.clearance_m = clearance;
      if (k % 2 == 0) {
        o.centre = c;
        o.radius_m = size / 2;
      } else {
        const double t = uniform(0, M_PI / 2), h = size / 2;
        for (auto [a, b] : {std::pair{-h, -h}, {h, -h}, {h, h}, {-h, h}})
          o.polygon.outer.points.push_back({c.x_m + a * std::cos(t) - b * std::sin(t),
                                            c.y_m + a * std::sin(t) + b * std::cos(t)});
      }
      site.obstacles.push_back(o);
      placed.push_back({c, size + clearance});
      ++k;
    }
    Orient(&site.pour);
    std::string error;
    if (ValidateSite(site, &error)) return site;
  }
}

inline double RingDistance(Point2 a, Point2 b, const Ring& ring) {
  double d = 1e300;
  for (size_t i = 0; i < ring.points.size(); ++i)
    d = std::min(d, DistanceBetweenSegments(a, b, ring.points[i],
                                            ring.points[(i + 1) % ring.points.size()]));
  return d;
}

// How far the capsule of radius `reach` about segment ab intrudes where no disc may be: outside
// the pour, into a blockout, or within an obstacle's clearance (true circles for round ones).
// 0 if it keeps clear.
inline double Intrusion(Point2 a, Point2 b, double reach, const Site& site) {
  double worst = 0.0;
  const Point2 mid{0.5 * (a.x_m + b.x_m), 0.5 * (a.y_m + b.y_m)};
  if (!Contains(site.pour, mid)) return reach;
  worst = std::max(worst, reach - RingDistance(a, b, site.pour.outer));
  for (const Ring& hole : site.pour.holes)
    worst = std::max(worst, reach - RingDistance(a, b, hole));
  for (const Obstacle& o : site.obstacles) {
    const double keep = reach + o.clearance_m;
    if (o.is_circle()) {
      worst = std::max(worst, keep + o.radius_m - DistanceToSegment(o.centre, a, b));
    } else {
      if (Contains(o.polygon.outer, mid)) return keep;
      worst = std::max(worst, keep - RingDistance(a, b, o.polygon.outer));
    }
  }
  return worst;
}

}  // namespace trowel::coverage::testing
