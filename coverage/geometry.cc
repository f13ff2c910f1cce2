#include "coverage/geometry.h"

#include <algorithm>
#include <cmath>

namespace trowel::coverage {

double SignedArea(const Ring& ring) {
  const auto& p = ring.points;
  double twice = 0.0;
  for (size_t i = 0, n = p.size(); i < n; ++i) {
    const Point2& a = p[i];
    const Point2& b = p[(i + 1) % n];
    twice += a.x_m * b.y_m - b.x_m * a.y_m;
  }
  return 0.5 * twice;
}

double Area(const PolygonWithHoles& polygon) {
  double area = std::fabs(SignedArea(polygon.outer));
  for (const Ring& hole : polygon.holes) area -= std::fabs(SignedArea(hole));
  return area;
}

double Area(const Region& region) {
  double area = 0.0;
  for (const PolygonWithHoles& polygon : region) area += Area(polygon);
  return area;
}

bool Contains(const Ring& ring, Point2 q) {
  const auto& p = ring.points;
  bool inside = false;
  for (size_t i = 0, n = p.size(), j = n - 1; i < n; j = i++) {
    if ((p[i].y_m > q.y_m) != (p[j].y_m > q.y_m)) {
      const double x =
          p[j].x_m + (q.y_m - p[j].y_m) / (p[i].y_m - p[j].y_m) * (p[i].x_m - p[j].x_m);
      if (q.x_m < x) inside = !inside;
    }
  }
  return inside;
}

bool Contains(const PolygonWithHoles& polygon, Point2 p) {
  if (!Contains(polygon.outer, p)) return false;
  for (const Ring& hole : polygon.holes)
    if (Contains(hole, p)) return false;
  return true;
}

bool Contains(const Region& region, Point2 p) {
  for (const PolygonWithHoles& polygon : region)
    if (Contains(polygon, p)) return true;
  return false;
}

Point2 Rotate(Point2 p, double angle_rad) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  return {c * p.x_m - s * p.y_m, s * p.x_m + c * p.y_m};
}

Ring Rotate(const Ring& ring, double angle_rad) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  Ring out;
  out.points.reserve(ring.points.size());
  for (const Point2& p : ring.points)
    out.points.push_back({c * p.x_m - s * p.y_m, s * p.x_m + c * p.y_m});
  return out;
}

PolygonWithHoles Rotate(const PolygonWithHoles& polygon, double angle_rad) {
  PolygonWithHoles out;
  out.outer = Rotate(polygon.outer, angle_rad);
  for (const Ring& hole : polygon.holes) out.holes.push_back(Rotate(hole, angle_rad));
  return out;
}

Region Rotate(const Region& region, double angle_rad) {
  Region out;
  out.reserve(region.size());
  for (const PolygonWithHoles& polygon : region) out.push_back(Rotate(polygon, angle_rad));
  return out;
}

void Orient(PolygonWithHoles* polygon) {
  if (SignedArea(polygon->outer) < 0.0)
    std::reverse(polygon->outer.points.begin(), polygon->outer.points.end());
  for (Ring& hole : polygon->holes)
    if (SignedArea(hole) > 0.0) std::reverse(hole.points.begin(), hole.points.end());
}

Box2 Bounds(const Ring& ring) {
  Box2 box;
  for (const Point2& p : ring.points) {
    if (box.empty) {
      box = {p.x_m, p.y_m, p.x_m, p.y_m, false};
      continue;
    }
    box.min_x_m = std::min(box.min_x_m, p.x_m);
    box.min_y_m = std::min(box.min_y_m, p.y_m);
    box.max_x_m = std::max(box.max_x_m, p.x_m);
    box.max_y_m = std::max(box.max_y_m, p.y_m);
  }
  return box;
}

Box2 Bounds(const Region& region) {
  Box2 box;
  for (const PolygonWithHoles& polygon : region) {
    const Box2 b = Bounds(polygon.outer);
    if (b.empty) continue;
    if (box.empty) {
      box = b;
      continue;
    }
    box.min_x_m = std::min(box.min_x_m, b.min_x_m);
    box.min_y_m = std::min(box.min_y_m, b.min_y_m);
    box.max_x_m = std::max(box.max_x_m, b.max_x_m);
    box.max_y_m = std::max(box.max_y_m, b.max_y_m);
  }
  return box;
}

namespace {

void AddCrossings(const Ring& ring, double x, std::vector<double>* ys) {
  const auto& p = ring.points;
  for (size_t i = 0, n = p.size(), j = n - 1; i < n; j = i++) {
    const Point2& a = p[j];
    const Point2& b = p[i];
    // Half-open in x so that a vertex on the line counts once.
    if ((a.x_m <= x && x < b.x_m) || (b.x_m <= x && x < a.x_m)) {
      ys->push_back(a.y_m + (x - a.x_m) / (b.x_m - a.x_m) * (b.y_m - a.y_m));
    }
  }
}

std::vector<std::pair<double, double>> Pair(std::vector<double>* ys) {
  std::sort(ys->begin(), ys->end());
  std::vector<std::pair<double, double>> out;
  for (size_t i = 0; i + 1 < ys->size(); i += 2) out.emplace_back((*ys)[i], (*ys)[i + 1]);
  return out;
}

}  // namespace

std::vector<std::pair<double, double>> VerticalSlice(const Region& region, double x_m) {
  std::vector<double> ys;
  for (const PolygonWithHoles& polygon : region) {
    AddCrossings(polygon.outer, x_m, &ys);
    for (const Ring& hole : polygon.holes) AddCrossings(hole, x_m, &ys);
  }
  return Pair(&ys);
}

std::vector<std::pair<double, double>> VerticalSlice(const Ring& ring, double x_m) {
  std::vector<double> ys;
  AddCrossings(ring, x_m, &ys);
  return Pair(&ys);
}

double WrapAngle(double angle_rad) {
  // std::remainder is exact and lands in [−π, π]; −π (at a tie) is moved to +π.
  const double a = std::remainder(angle_rad, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

Ring Simplified(const Ring& ring, double tolerance_m) {
  std::vector<Point2> p;
  p.reserve(ring.points.size());
  for (const Point2& q : ring.points)
    if (p.empty() || std::hypot(p.back().x_m - q.x_m, p.back().y_m - q.y_m) > tolerance_m)
      p.push_back(q);
  while (p.size() > 1 &&
         std::hypot(p.front().x_m - p.back().x_m, p.front().y_m - p.back().y_m) <= tolerance_m)
    p.pop_back();
  bool changed = true;
  while (changed && p.size() >= 3) {
    changed = false;
    for (size_t i = 0; i < p.size() && p.size() >= 3; ++i) {
      const Point2 a = p[(i + p.size() - 1) % p.size()], b = p[i], c = p[(i + 1) % p.size()];
      const double cross = (b.x_m - a.x_m) * (c.y_m - a.y_m) - (b.y_m - a.y_m) * (c.x_m - a.x_m);
      const double base = std::hypot(c.x_m - a.x_m, c.y_m - a.y_m);
      const bool forward =
          (b.x_m - a.x_m) * (c.x_m - b.x_m) + (b.y_m - a.y_m) * (c.y_m - b.y_m) >= 0.0;
      if (base <= tolerance_m || (forward && std::fabs(cross) <= tolerance_m * base)) {
        p.erase(p.begin() + static_cast<std::ptrdiff_t>(i));
        changed = true;
      }
    }
  }
  return Ring{p};
}

Ring CirclePolygon(Point2 centre, double radius_m, int sides, bool circumscribed) {
  const double vertex_radius = circumscribed ? radius_m / std::cos(M_PI / sides) : radius_m;
  Ring ring;
  ring.points.reserve(static_cast<size_t>(sides));
  for (int i = 0; i < sides; ++i) {
    const double a = 2.0 * M_PI * i / sides;
    ring.points.push_back(
        {centre.x_m + vertex_radius * std::cos(a), centre.y_m + vertex_radius * std::sin(a)});
  }
  return ring;
}

}  // namespace trowel::coverage
