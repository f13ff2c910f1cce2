#include "coverage/lanes.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace trowel::coverage {
namespace {

using Interval = std::pair<double, double>;

constexpr double kInside_m = 1e-6;

// The lateral strips (across the lane) that a lane at offset x finishes: one strip when the
// discs overlap, two with the gap between them otherwise.
std::vector<Interval> Strips(double x, const Footprint& f) {
  const double l = f.half_spacing_m, r = f.disc_radius_m;
  if (l <= r) return {{x - l - r, x + l + r}};
  return {{x - l - r, x - l + r}, {x + l - r, x + l + r}};
}

// The first point of [from, to] that no strip of the lanes at `offsets` covers, if any.
std::optional<double> FirstUncovered(const std::vector<double>& offsets, const Footprint& f,
                                     double from, double to, double tolerance) {
  std::vector<Interval> strips;
  for (double x : offsets)
    for (const Interval& s : Strips(x, f)) strips.push_back(s);
  std::sort(strips.begin(), strips.end());
  double covered_to = from;
  for (const Interval& s : strips) {
    if (s.first > covered_to + tolerance) break;
    covered_to = std::max(covered_to, s.second);
  }
  if (covered_to + tolerance >= to) return std::nullopt;
  return covered_to;
}

// Intervals of `a` within `b` (both sorted, disjoint).
std::vector<Interval> Intersect(const std::vector<Interval>& a, const std::vector<Interval>& b) {
  std::vector<Interval> out;
  for (const Interval& p : a)
    for (const Interval& q : b) {
      const double lo = std::max(p.first, q.first), hi = std::min(p.second, q.second);
      if (hi >= lo) out.emplace_back(lo, hi);
    }
  std::sort(out.begin(), out.end());
  return out;
}

// Runs of admissible centres along the slice at lane-normal offset x within the cell.
std::vector<Interval> Runs(const Region& centres, const Ring& cell, double x) {
  return Intersect(VerticalSlice(centres, x), VerticalSlice(cell, x));
}

// The offsets across [left, right] at which the cell holds some admissible centre: sampled
// every kScan_m, each change located by bisection. A pocket narrower than kScan_m may be
// missed; its area is then left to neighbouring lanes and the perimeter run.
std::vector<Interval> CentreExtents(const Region& centres, const Ring& cell, double left,
                                    double right) {
  constexpr double kScan_m = 0.1;
  auto has = [&](double x) { return !Runs(centres, cell, x).empty(); };
  auto edge = [&](double inside, double outside) {
    for (int i = 0; i < 40 && std::fabs(inside - outside) > 0.1 * kInside_m; ++i) {
      const double mid = 0.5 * (inside + outside);
      (has(mid) ? inside : outside) = mid;
    }
    return inside;
  };
  std::vector<Interval> extents;
  const int n = std::max(1, static_cast<int>(std::ceil((right - left) / kScan_m)));
  double previous_x = left;
  bool previous = has(left);
  double start = left;
  for (int k = 1; k <= n; ++k) {
    const double x = k == n ? right : left + (right - left) * k / n;
    const bool now = has(x);
    if (now && !previous) start = edge(x, previous_x);
    if (!now && previous) extents.emplace_back(start, edge(previous_x, x));
    previous = now;
    previous_x = x;
  }
  if (previous) extents.emplace_back(start, right);
  return extents;
}

// Whether lanes of this cell must come closer than a reach to its side at lane-normal offset x
// (its left side for direction -1, right for +1). Not at the slab's edge: no closer is
// admissible. At a wall between cells, only if the cells across cannot finish this cell up to
// the wall, that is, if admissible centres a reach beyond the wall do not run along it (to
// within a reach of its ends, which their turns cover).
bool MustApproachSide(const Ring& cell, double x, double direction, const Region& cells,
                      const Region& centres, double reach) {
  double low = 1e300, high = -1e300;
  for (const Point2& p : cell.points)
    if (std::fabs(p.x_m - x) <= 1e-9 * std::max(1.0, std::fabs(x))) {
      low = std::min(low, p.y_m);
      high = std::max(high, p.y_m);
    }
  if (!(high - low > 10 * kInside_m)) return false;
  bool wall = false;
  const auto beyond = VerticalSlice(cells, x + direction * 10 * kInside_m);
  for (double t : {0.1, 0.3, 0.5, 0.7, 0.9}) {
    const double y = low + t * (high - low);
    for (const auto& [from, to] : beyond) wall = wall || (from < y && y < to);
  }
  if (!wall) return false;
  double along = 0.0;
  for (const auto& [from, to] : VerticalSlice(centres, x + direction * (reach + kInside_m)))
    along += std::max(0.0, std::min(to, high) - std::max(from, low));
  return along < (high - low) - 2.0 * reach - 10 * kInside_m;
}

// Lane offsets spread evenly over [first, last], never further apart than `spacing`; when the
// discs leave a gap between them, more offsets until some disc passes over every point of
// [from, to] (lane-normal coordinates), as far as offsets in [first, last] can reach.
std::vector<double> Offsets(double first, double last, double from, double to, const Footprint& f,
                            double spacing) {
  std::vector<double> offsets;
  const int gaps = static_cast<int>(std::ceil((last - first) / spacing - 1e-9));
  for (int k = 0; k <= gaps; ++k)
    offsets.push_back(gaps == 0 ? 0.5 * (first + last) : first + (last - first) * k / gaps);
  if (f.gap_width_m() <= 0.0) return offsets;
  // Add the largest offset that puts a disc over the first unfinished point, until none is left
  // (or none can be reached). Looser than the lanes' micrometre inset, which is not a gap.
  const double tolerance = 10 * kInside_m;
  const double l = f.half_spacing_m, r = f.disc_radius_m;
  for (int guard = 0; guard < 10000; ++guard) {
    const auto u = FirstUncovered(offsets, f, from, to, tolerance);
    if (!u) break;
    double best = -1e300;
    for (double x : {std::min(*u + l + r, last), std::min(*u - l + r, last)}) {
      x = std::max(x, first);
      for (const Interval& s : Strips(x, f))
        if (s.first <= *u + tolerance && *u < s.second - tolerance) best = std::max(best, x);
    }
    if (best == -1e300) break;
    offsets.push_back(best);
    std::sort(offsets.begin(), offsets.end());
  }
  return offsets;
}

// Whether segment ab stays in the region, allowing `tolerance` outside its boundary: no proper
// crossing of a boundary edge, and sample points inside or within tolerance of the boundary.
bool SegmentAdmissible(Point2 a, Point2 b, const Region& region, double tolerance) {
  auto cross = [](Point2 o, Point2 p, Point2 q) {
    return (p.x_m - o.x_m) * (q.y_m - o.y_m) - (p.y_m - o.y_m) * (q.x_m - o.x_m);
  };
  auto near_boundary = [&](Point2 p) {
    double d = 1e300;
    for (const PolygonWithHoles& polygon : region) {
      auto scan = [&](const Ring& ring) {
        for (size_t i = 0; i < ring.points.size(); ++i)
          d = std::min(
              d, DistanceToSegment(p, ring.points[i], ring.points[(i + 1) % ring.points.size()]));
      };
      scan(polygon.outer);
      for (const Ring& hole : polygon.holes) scan(hole);
    }
    return d <= tolerance;
  };
  for (const PolygonWithHoles& polygon : region) {
    auto crosses = [&](const Ring& ring) {
      for (size_t i = 0; i < ring.points.size(); ++i) {
        const Point2 c = ring.points[i], d = ring.points[(i + 1) % ring.points.size()];
        const double d1 = cross(c, d, a), d2 = cross(c, d, b), d3 = cross(a, b, c),
                     d4 = cross(a, b, d);
        const double scale = std::hypot(d.x_m - c.x_m, d.y_m - c.y_m);
        const double scale2 = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
        // Strictly on opposite sides by more than the tolerance.
        if (((d1 > tolerance * scale && d2 < -tolerance * scale) ||
             (d1 < -tolerance * scale && d2 > tolerance * scale)) &&
            ((d3 > tolerance * scale2 && d4 < -tolerance * scale2) ||
             (d3 < -tolerance * scale2 && d4 > tolerance * scale2)))
          return true;
      }
      return false;
    };
    if (crosses(polygon.outer)) return false;
    for (const Ring& hole : polygon.holes)
      if (crosses(hole)) return false;
  }
  const double length = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
  // Crossings are caught above; samples only tell inside from outside between them.
  const int samples = std::max(2, static_cast<int>(std::ceil(length / 0.5)));
  for (int k = 0; k <= samples; ++k) {
    const double t = static_cast<double>(k) / samples;
    const Point2 p{a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m)};
    if (!Contains(region, p) && !near_boundary(p)) return false;
  }
  return true;
}

}  // namespace

double PerimeterRun::length_m() const {
  double total = 0.0;
  for (size_t i = 0; i < path.points.size(); ++i) {
    const Point2 a = path.points[i], b = path.points[(i + 1) % path.points.size()];
    total += std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
  }
  return total;
}

std::vector<PerimeterRun> PerimeterRuns(const Region& admissible_centres, int pass) {
  std::vector<PerimeterRun> runs;
  for (const PolygonWithHoles& polygon : admissible_centres) {
    runs.push_back({polygon.outer, pass});
    for (const Ring& hole : polygon.holes) runs.push_back({hole, pass});
  }
  return runs;
}

double Link::length_m() const { return std::hypot(end.x_m - start.x_m, end.y_m - start.y_m); }

std::vector<Link> LinkLanes(const std::vector<Lane>& lanes, const Region& admissible_centres) {
  std::vector<Link> links;
  for (size_t i = 0; i + 1 < lanes.size(); ++i) {
    const Lane &a = lanes[i], &b = lanes[i + 1];
    if (a.pass != b.pass || a.cell != b.cell) continue;
    if (!SegmentAdmissible(a.end, b.start, admissible_centres, 2.0 * kInside_m)) continue;
    links.push_back({a.end, b.start, a.pass, a.cell, static_cast<int>(i)});
  }
  return links;
}

double Lane::length_m() const { return std::hypot(end.x_m - start.x_m, end.y_m - start.y_m); }

double Lane::heading_rad() const { return std::atan2(end.y_m - start.y_m, end.x_m - start.x_m); }

bool LaneOptions::IsValid(std::string* error) const {
  if (std::isfinite(overlap) && overlap >= 0.0 && overlap < 1.0) return true;
  if (error) *error = "overlap must be in [0, 1), got " + std::to_string(overlap);
  return false;
}

double LaneSpacing_m(const Footprint& footprint, const LaneOptions& options) {
  return footprint.swath_width_m() * (1.0 - options.overlap);
}

std::vector<Lane> LayLanes(const Decomposition& decomposition, const Region& admissible_centres,
                           const Footprint& footprint, const LaneOptions& options, int pass) {
  std::string error;
  if (!footprint.IsValid(&error)) throw std::invalid_argument("LayLanes: " + error);
  if (!options.IsValid(&error)) throw std::invalid_argument("LayLanes: " + error);
  // Same frame as the decomposition: lanes along +y, offsets along x.
  const double to_frame = M_PI / 2.0 - decomposition.sweep_angle_rad;
  const Region centres = Rotate(admissible_centres, to_frame);
  const double spacing = LaneSpacing_m(footprint, options);
  const double reach = footprint.reach_m();
  Region cells;  // the decomposed region, in the frame
  for (const Cell& cell : decomposition.cells)
    cells.push_back({Rotate(cell.boundary, to_frame), {}});

  std::vector<Lane> lanes;
  for (const Cell& cell : decomposition.cells) {
    const Ring& ring = cells[static_cast<size_t>(cell.id)].outer;
    const Box2 box = Bounds(ring);
    const double left = box.min_x_m, right = box.max_x_m;
    const std::vector<Interval> extents = CentreExtents(centres, ring, left, right);
    if (extents.empty()) continue;
    // Lanes go only where the cell holds admissible centres, and stay a reach inside its sides,
    // so that swaths from the two sides of a wall meet at it, unless the cells across cannot
    // reach the wall (MustApproachSide).
    std::vector<double> offsets;
    const double low =
        MustApproachSide(ring, left, -1.0, cells, centres, reach) ? left : left + reach;
    const double high =
        MustApproachSide(ring, right, 1.0, cells, centres, reach) ? right : right - reach;
    for (const Interval& e : extents) {
      const double first = std::max(e.first, low) + kInside_m;
      const double last = std::min(e.second, high) - kInside_m;
      if (last < first) continue;
      const auto more = Offsets(first, last, std::max(left, e.first - reach),
                                std::min(right, e.second + reach), footprint, spacing);
      offsets.insert(offsets.end(), more.begin(), more.end());
    }
    if (offsets.empty()) {
      // Narrower than a swath (or admissible only near its sides): one lane, at the admissible
      // offset nearest the middle. Its swath spills into the neighbours but stays on the slab.
      const double middle = 0.5 * (left + right);
      double best = extents[0].first, distance = 1e300;
      for (const Interval& e : extents) {
        const double x =
            std::clamp(middle, e.first + kInside_m, std::max(e.first, e.second - kInside_m));
        if (std::fabs(x - middle) < distance) best = x, distance = std::fabs(x - middle);
      }
      offsets.push_back(best);
    }
    int k = 0;
    for (double x : offsets) {
      std::vector<Interval> runs = Runs(centres, ring, x);
      if (runs.empty()) continue;
      const bool up = (k++ % 2) == 0;
      if (!up) std::reverse(runs.begin(), runs.end());
      for (const Interval& run : runs) {
        const Point2 low_end{x, run.first}, high_end{x, run.second};
        Lane lane;
        lane.start = Rotate(up ? low_end : high_end, -to_frame);
        lane.end = Rotate(up ? high_end : low_end, -to_frame);
        lane.pass = pass;
        lane.cell = cell.id;
        lanes.push_back(lane);
      }
    }
  }
  return lanes;
}

}  // namespace trowel::coverage
