#include "coverage/verification.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <stdexcept>

#include "coverage/internal/cgal_ops.h"

namespace trowel::coverage {
namespace {

constexpr int kMaxPasses = 32;

// A grid of cells over the region's bounds; a cell is "at" its centre.
class Raster {
 public:
  Raster(const Region& region, double cell_m) : cell_(cell_m) {
    const Box2 box = Bounds(region);
    if (box.empty) return;
    x0_ = box.min_x_m;
    y0_ = box.min_y_m;
    nx_ = std::max(1, static_cast<int>(std::ceil((box.max_x_m - x0_) / cell_)));
    ny_ = std::max(1, static_cast<int>(std::ceil((box.max_y_m - y0_) / cell_)));
    inside_.assign(static_cast<size_t>(nx_) * ny_, 0);
    mask_.assign(inside_.size(), 0);
    // Scanline fill of the region at cell centres, even-odd over all rings.
    struct Edge {
      double y_low, y_high, x_at_low, dx_dy;
    };
    std::vector<Edge> edges;
    auto add = [&](const Ring& ring) {
      const auto& p = ring.points;
      for (size_t i = 0; i < p.size(); ++i) {
        Point2 a = p[i], b = p[(i + 1) % p.size()];
        if (a.y_m == b.y_m) continue;
        if (a.y_m > b.y_m) std::swap(a, b);
        edges.push_back({a.y_m, b.y_m, a.x_m, (b.x_m - a.x_m) / (b.y_m - a.y_m)});
      }
    };
    for (const PolygonWithHoles& polygon : region) {
      add(polygon.outer);
      for (const Ring& hole : polygon.holes) add(hole);
    }
    std::sort(edges.begin(), edges.end(),
              [](const Edge& a, const Edge& b) { return a.y_low < b.y_low; });
    std::vector<const Edge*> active;
    std::vector<double> xs;
    size_t next = 0;
    for (int j = 0; j < ny_; ++j) {
      const double y = RowY(j);
      while (next < edges.size() && edges[next].y_low <= y) active.push_back(&edges[next++]);
      active.erase(std::remove_if(active.begin(), active.end(),
                                  [&](const Edge* e) { return e->y_high <= y; }),
                   active.end());
      xs.clear();
      for (const Edge* e : active)
        if (e->y_low <= y && y < e->y_high) xs.push_back(e->x_at_low + (y - e->y_low) * e->dx_dy);
      std::sort(xs.begin(), xs.end());
      for (size_t k = 0; k + 1 < xs.size(); k += 2) {
        const auto [i0, i1] = Columns(xs[k], xs[k + 1]);
        for (int i = i0; i <= i1; ++i) {
          inside_[Index(i, j)] = 1;
          ++inside_count_;
        }
      }
    }
  }

  double RowY(int j) const { return y0_ + (j + 0.5) * cell_; }

  // Columns whose centres lie in [x_low, x_high], clipped to the grid (may be empty: i0 > i1).
  std::pair<int, int> Columns(double x_low, double x_high) const {
    const int i0 = std::max(0, static_cast<int>(std::ceil((x_low - x0_) / cell_ - 0.5)));
    const int i1 = std::min(nx_ - 1, static_cast<int>(std::floor((x_high - x0_) / cell_ - 0.5)));
    return {i0, i1};
  }

  // Rows whose centres lie in [y_low, y_high].
  std::pair<int, int> Rows(double y_low, double y_high) const {
    const int j0 = std::max(0, static_cast<int>(std::ceil((y_low - y0_) / cell_ - 0.5)));
    const int j1 = std::min(ny_ - 1, static_cast<int>(std::floor((y_high - y0_) / cell_ - 0.5)));
    return {j0, j1};
  }

  void MarkRun(int j, double x_low, double x_high, uint32_t bit) {
    if (x_high < x_low) return;
    const auto [i0, i1] = Columns(x_low, x_high);
    uint32_t* row = &mask_[Index(0, j)];
    for (int i = i0; i <= i1; ++i) row[i] |= bit;
  }

  // The capsule of radius rho about segment ab: each row meets it in one interval, the hull of
  // where it meets the two end discs and the rectangle between them.
  void MarkCapsule(Point2 a, Point2 b, double rho, uint32_t bit) {
    if (nx_ == 0) return;
    const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m, length = std::hypot(dx, dy);
    const double nx = length > 0 ? -dy / length * rho : 0.0,
                 ny = length > 0 ? dx / length * rho : 0.0;
    const Point2 quad[4] = {{a.x_m + nx, a.y_m + ny},
                            {b.x_m + nx, b.y_m + ny},
                            {b.x_m - nx, b.y_m - ny},
                            {a.x_m - nx, a.y_m - ny}};
    // The quad's edges with their rows' y-range, so each row only visits the edges it meets.
    struct Side {
      Point2 p, q;
      double y_low, y_high;
    };
    Side sides[4];
    int side_count = 0;
    if (length > 0.0)
      for (int k = 0; k < 4; ++k) {
        const Point2 p = quad[k], q = quad[(k + 1) % 4];
        sides[side_count++] = {p, q, std::min(p.y_m, q.y_m), std::max(p.y_m, q.y_m)};
      }
    const auto [j0, j1] = Rows(std::min(a.y_m, b.y_m) - rho, std::max(a.y_m, b.y_m) + rho);
    for (int j = j0; j <= j1; ++j) {
      const double y = RowY(j);
      double lo = 1e300, hi = -1e300;
      for (const Point2& c : {a, b}) {
        const double h = rho * rho - (y - c.y_m) * (y - c.y_m);
        if (h >= 0.0) {
          const double w = std::sqrt(h);
          lo = std::min(lo, c.x_m - w);
          hi = std::max(hi, c.x_m + w);
        }
      }
      for (int k = 0; k < side_count; ++k) {
        const Side& e = sides[k];
        if (y < e.y_low || y > e.y_high) continue;
        const Point2 p = e.p, q = e.q;
        const double x =
            p.y_m == q.y_m ? p.x_m : p.x_m + (y - p.y_m) / (q.y_m - p.y_m) * (q.x_m - p.x_m);
        lo = std::min(lo, x);
        hi = std::max(hi, x);
        if (p.y_m == q.y_m) {
          lo = std::min(lo, q.x_m);
          hi = std::max(hi, q.x_m);
        }
      }
      MarkRun(j, lo, hi, bit);
    }
  }

  // The annulus inner..outer about c (inner may be 0: a disc).
  void MarkAnnulus(Point2 c, double inner, double outer, uint32_t bit) {
    if (nx_ == 0) return;
    const auto [j0, j1] = Rows(c.y_m - outer, c.y_m + outer);
    for (int j = j0; j <= j1; ++j) {
      const double dy = RowY(j) - c.y_m;
      const double wo = std::sqrt(std::max(0.0, outer * outer - dy * dy));
      const double hi2 = inner * inner - dy * dy;
      if (inner <= 0.0 || hi2 <= 0.0) {
        MarkRun(j, c.x_m - wo, c.x_m + wo, bit);
      } else {
        const double wi = std::sqrt(hi2);
        MarkRun(j, c.x_m - wo, c.x_m - wi, bit);
        MarkRun(j, c.x_m + wi, c.x_m + wo, bit);
      }
    }
  }

  CoverageReport Report(double region_area_m2, int pass_count) const {
    CoverageReport report;
    report.reachable_area_m2 = region_area_m2;
    std::vector<long> per_pass(static_cast<size_t>(pass_count), 0);
    long any = 0;
    for (size_t k = 0; k < inside_.size(); ++k) {
      if (!inside_[k]) continue;
      const uint32_t m = mask_[k];
      any += (m != 0);
      for (int p = 0; p < pass_count; ++p) per_pass[static_cast<size_t>(p)] += (m >> p) & 1u;
    }
    auto ratio = [&](long count) {
      return inside_count_ > 0 ? static_cast<double>(count) / inside_count_ : 0.0;
    };
    report.coverage_ratio = ratio(any);
    report.covered_area_m2 = report.coverage_ratio * region_area_m2;
    for (int p = 0; p < pass_count; ++p) {
      const double r = ratio(per_pass[static_cast<size_t>(p)]);
      report.passes.push_back({p, r * region_area_m2, r});
    }
    report.uncovered = Uncovered();
    report.uncovered_area_m2 = region_area_m2 - report.covered_area_m2;
    return report;
  }

 private:
  size_t Index(int i, int j) const { return static_cast<size_t>(j) * nx_ + i; }
  bool Hole(int i, int j) const {
    return i >= 0 && j >= 0 && i < nx_ && j < ny_ && inside_[Index(i, j)] &&
           mask_[Index(i, j)] == 0;
  }

  // Boundary of the uncovered cells as rings along cell edges: directed edges with the
  // uncovered cell on their left, linked at grid vertices preferring the left turn (so cells
  // touching only at a corner stay apart and every ring is simple). CCW rings are outers.
  Region Uncovered() const {
    // Vertex (i, j) is the cell corner at x0 + i·cell, y0 + j·cell. Directions: 0 E, 1 N, 2 W, 3 S.
    std::multimap<std::pair<int, int>, int> out_edges;  // start vertex -> direction
    for (int j = 0; j < ny_; ++j)
      for (int i = 0; i < nx_; ++i) {
        if (!Hole(i, j)) continue;
        if (!Hole(i, j - 1)) out_edges.insert({{i, j}, 0});
        if (!Hole(i + 1, j)) out_edges.insert({{i + 1, j}, 1});
        if (!Hole(i, j + 1)) out_edges.insert({{i + 1, j + 1}, 2});
        if (!Hole(i - 1, j)) out_edges.insert({{i, j + 1}, 3});
      }
    static const int step[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
    std::vector<Ring> outers, holes;
    while (!out_edges.empty()) {
      auto it = out_edges.begin();
      const std::pair<int, int> start = it->first;
      std::pair<int, int> at = start;
      int dir = it->second;
      out_edges.erase(it);
      Ring ring;
      int previous = -1;
      while (true) {
        if (dir != previous)
          ring.points.push_back({x0_ + at.first * cell_, y0_ + at.second * cell_});
        previous = dir;
        at = {at.first + step[dir][0], at.second + step[dir][1]};
        if (at == start) break;
        const auto range = out_edges.equal_range(at);
        if (range.first == range.second) break;  // cannot happen: every vertex balances
        auto chosen = range.first;
        bool found = false;
        for (int turn : {1, 0, 3}) {  // left, straight, right
          for (auto e = range.first; e != range.second && !found; ++e)
            if (e->second == (dir + turn) % 4) {
              chosen = e;
              found = true;
            }
          if (found) break;
        }
        dir = chosen->second;
        out_edges.erase(chosen);
      }
      if (ring.points.size() >= 3) (SignedArea(ring) > 0 ? outers : holes).push_back(ring);
    }
    Region out;
    for (const Ring& o : outers) out.push_back({o, {}});
    for (const Ring& h : holes) {
      // The hole lies in the smallest outer containing a point just inside its first edge.
      const Point2 a = h.points[0], b = h.points[1];
      const double len = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
      const Point2 probe{0.5 * (a.x_m + b.x_m) - 0.25 * cell_ * (b.y_m - a.y_m) / len,
                         0.5 * (a.y_m + b.y_m) + 0.25 * cell_ * (b.x_m - a.x_m) / len};
      int best = -1;
      double best_area = 1e300;
      for (size_t k = 0; k < out.size(); ++k) {
        const double area = SignedArea(out[k].outer);
        if (area < best_area && Contains(out[k].outer, probe)) {
          best = static_cast<int>(k);
          best_area = area;
        }
      }
      if (best >= 0) out[static_cast<size_t>(best)].holes.push_back(h);
    }
    return out;
  }

  double cell_;
  double x0_ = 0.0, y0_ = 0.0;
  int nx_ = 0, ny_ = 0;
  std::vector<uint8_t> inside_;
  std::vector<uint32_t> mask_;
  long inside_count_ = 0;
};

void CheckArguments(const char* who, const Footprint& footprint, const RasterOptions& options) {
  std::string error;
  if (!footprint.IsValid(&error)) throw std::invalid_argument(std::string(who) + ": " + error);
  if (!options.IsValid(&error)) throw std::invalid_argument(std::string(who) + ": " + error);
}

uint32_t PassBit(const char* who, int pass) {
  if (pass < 0 || pass >= kMaxPasses)
    throw std::invalid_argument(std::string(who) + ": pass " + std::to_string(pass) +
                                " is outside 0.." + std::to_string(kMaxPasses - 1));
  return 1u << pass;
}

// Disc centres of a pose: body (0, ±L).
std::pair<Point2, Point2> Discs(double x, double y, double heading, double l) {
  const double lx = -std::sin(heading) * l, ly = std::cos(heading) * l;
  return {{x + lx, y + ly}, {x - lx, y - ly}};
}

// A capsule polygon about segment ab; half circles with `half_sides` edges each.
Ring CapsulePolygon(Point2 a, Point2 b, double rho, int half_sides) {
  const double length = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
  if (length <= 1e-12) return CirclePolygon(a, rho, 2 * half_sides, false);
  const double heading = std::atan2(b.y_m - a.y_m, b.x_m - a.x_m);
  Ring ring;
  for (int k = 0; k <= half_sides; ++k) {
    const double t = heading - M_PI / 2 + M_PI * k / half_sides;
    ring.points.push_back({b.x_m + rho * std::cos(t), b.y_m + rho * std::sin(t)});
  }
  for (int k = 0; k <= half_sides; ++k) {
    const double t = heading + M_PI / 2 + M_PI * k / half_sides;
    ring.points.push_back({a.x_m + rho * std::cos(t), a.y_m + rho * std::sin(t)});
  }
  return ring;
}

}  // namespace

bool RasterOptions::IsValid(std::string* error) const {
  if (std::isfinite(cell_size_m) && cell_size_m > 0.0 && cell_size_m <= 0.05) return true;
  if (error) *error = "raster cell_size_m must be in (0, 0.05], got " + std::to_string(cell_size_m);
  return false;
}

// A disc's straight run so far: consecutive capsules along one line (a lane, a straight leg)
// are one capsule from the run's start to its end, which marks the same cells as the chain of
// short ones (to a nanometre), for a fraction of the work.
struct DiscRun {
  Point2 start, end;
  uint32_t bit = 0;
  bool open = false;

  // Whether p goes straight on: within a nanometre of the run's line, not back along it.
  bool Continues(Point2 p) const {
    if (!open) return false;
    const double dx = end.x_m - start.x_m, dy = end.y_m - start.y_m;
    const double ex = p.x_m - end.x_m, ey = p.y_m - end.y_m;
    const double length = std::hypot(dx, dy);
    if (length < 1e-12) return std::hypot(ex, ey) < 1e-12;  // standing still
    return dx * ex + dy * ey >= 0.0 && std::fabs(dx * ey - dy * ex) <= 1e-9 * length;
  }
};

struct TrajectoryCoverage::Impl {
  Impl(const Region& reachable, const Footprint& footprint, double cell_size_m)
      : raster(reachable, cell_size_m),
        area_m2(internal::ExactArea(reachable)),
        l(footprint.half_spacing_m),
        r(footprint.disc_radius_m) {}
  Raster raster;
  double area_m2;
  double l, r;
  int passes = 0;
  DiscRun runs[2];  // one per disc; the last pose so far ends both

  // Marks a run (its end's disc included) on `into`.
  void Flush(const DiscRun& run, Raster* into) const {
    if (run.open) into->MarkCapsule(run.start, run.end, r, run.bit);
  }
};
TrajectoryCoverage::TrajectoryCoverage(const Region& reachable, const Footprint& footprint,
                                       const RasterOptions& options) {
  CheckArguments("VerifyCoverage", footprint, options);
  impl_ = std::make_unique<Impl>(reachable, footprint, options.cell_size_m);
}
TrajectoryCoverage::~TrajectoryCoverage() = default;
TrajectoryCoverage::TrajectoryCoverage(const TrajectoryCoverage& other)
    : impl_(std::make_unique<Impl>(*other.impl_)) {}
TrajectoryCoverage& TrajectoryCoverage::operator=(const TrajectoryCoverage& other) {
  if (this != &other) *impl_ = *other.impl_;
  return *this;
}

void TrajectoryCoverage::Extend(const std::vector<TimedPose>& poses) {
  Impl& m = *impl_;
  // Each pose's discs end one capsule and start the next; the sweep between two poses counts for
  // the earlier pose's pass. A disc's run is marked when the next pose leaves its line; the last
  // pose so far ends an open run (Report marks it on a copy, as the trajectory may go on).
  for (const TimedPose& q : poses) {
    const uint32_t bit = PassBit("VerifyCoverage", q.pass);  // throws outside 0..31
    m.passes = std::max(m.passes, q.pass + 1);
    const auto discs = Discs(q.x_m, q.y_m, q.heading_rad, m.l);
    const Point2 at[2] = {discs.first, discs.second};
    for (int d = 0; d < 2; ++d) {
      DiscRun& run = m.runs[d];
      if (q.set_down && run.open) {
        m.Flush(run, &m.raster);
        run.open = false;
      }
      if (run.Continues(at[d])) {
        run.end = at[d];
      } else if (run.open) {
        // A bend: the run so far is marked, and the capsule just driven starts the next run.
        m.Flush(run, &m.raster);
        run.start = run.end;
        run.end = at[d];
      } else {
        run.start = run.end = at[d];
        run.open = true;
      }
      // The capsule to the next pose counts for this pose's pass.
      if (run.bit != bit) {
        if (run.start.x_m != run.end.x_m || run.start.y_m != run.end.y_m) {
          m.Flush(run, &m.raster);
          run.start = run.end;
        }
        run.bit = bit;
      }
    }
  }
}

CoverageReport TrajectoryCoverage::Report() {
  Impl& m = *impl_;
  // The open runs are marked as they stand; should the trajectory go on, a run only grows, and
  // its longer capsule covers the same cells again.
  for (const DiscRun& run : m.runs) m.Flush(run, &m.raster);
  return m.raster.Report(m.area_m2, m.passes);
}

CoverageReport VerifyCoverage(const Region& reachable, const std::vector<TimedPose>& trajectory,
                              const Footprint& footprint, const RasterOptions& options) {
  TrajectoryCoverage coverage(reachable, footprint, options);
  coverage.Extend(trajectory);
  return coverage.Report();
}

CoverageReport LaneCoverage(const Region& reachable, const std::vector<Lane>& lanes,
                            const std::vector<Link>& links,
                            const std::vector<PerimeterRun>& perimeter_runs,
                            const Footprint& footprint, const RasterOptions& options) {
  CheckArguments("LaneCoverage", footprint, options);
  Raster raster(reachable, options.cell_size_m);
  int passes = 0;
  const double l = footprint.half_spacing_m, r = footprint.disc_radius_m;
  for (const Lane& lane : lanes) {
    const uint32_t bit = PassBit("LaneCoverage", lane.pass);
    passes = std::max(passes, lane.pass + 1);
    if (l <= r) {
      raster.MarkCapsule(lane.start, lane.end, l + r, bit);
      continue;
    }
    const double h = lane.heading_rad();
    const auto [s1, s2] = Discs(lane.start.x_m, lane.start.y_m, h, l);
    const auto [e1, e2] = Discs(lane.end.x_m, lane.end.y_m, h, l);
    raster.MarkCapsule(s1, e1, r, bit);
    raster.MarkCapsule(s2, e2, r, bit);
    raster.MarkAnnulus(lane.start, l - r, l + r, bit);
    raster.MarkAnnulus(lane.end, l - r, l + r, bit);
  }
  // A straight move with the heading along it; turns in place at its ends are drawn by callers.
  auto drive = [&](Point2 a, Point2 b, uint32_t bit) {
    if (l <= r) {
      raster.MarkCapsule(a, b, l + r, bit);
      return;
    }
    const double h = std::atan2(b.y_m - a.y_m, b.x_m - a.x_m);
    const auto [s1, s2] = Discs(a.x_m, a.y_m, h, l);
    const auto [e1, e2] = Discs(b.x_m, b.y_m, h, l);
    raster.MarkCapsule(s1, e1, r, bit);
    raster.MarkCapsule(s2, e2, r, bit);
  };
  for (const Link& link : links) {
    const uint32_t bit = PassBit("LaneCoverage", link.pass);
    passes = std::max(passes, link.pass + 1);
    drive(link.start, link.end, bit);
  }
  for (const PerimeterRun& run : perimeter_runs) {
    const uint32_t bit = PassBit("LaneCoverage", run.pass);
    passes = std::max(passes, run.pass + 1);
    const auto& p = run.path.points;
    for (size_t i = 0; i < p.size(); ++i) {
      drive(p[i], p[(i + 1) % p.size()], bit);
      if (l > r) raster.MarkAnnulus(p[i], l - r, l + r, bit);
    }
  }
  return raster.Report(internal::ExactArea(reachable), passes);
}

CoverageReport VerifyCoverageExact(const Region& reachable,
                                   const std::vector<TimedPose>& trajectory,
                                   const Footprint& footprint) {
  CheckArguments("VerifyCoverageExact", footprint, RasterOptions{});
  int passes = 0;
  for (const TimedPose& p : trajectory) {
    PassBit("VerifyCoverageExact", p.pass);
    passes = std::max(passes, p.pass + 1);
  }
  const double l = footprint.half_spacing_m, r = footprint.disc_radius_m;
  std::vector<Region> swept(static_cast<size_t>(passes));
  for (size_t k = 0; k < trajectory.size(); ++k) {
    const TimedPose& p = trajectory[k];
    const TimedPose& next = trajectory[std::min(k + 1, trajectory.size() - 1)];
    const TimedPose& q = next.set_down ? p : next;  // nothing swept into a set-down pose
    const auto [a1, a2] = Discs(p.x_m, p.y_m, p.heading_rad, l);
    const auto [b1, b2] = Discs(q.x_m, q.y_m, q.heading_rad, l);
    swept[static_cast<size_t>(p.pass)].push_back({CapsulePolygon(a1, b1, r, 48), {}});
    swept[static_cast<size_t>(p.pass)].push_back({CapsulePolygon(a2, b2, r, 48), {}});
  }
  CoverageReport report;
  report.reachable_area_m2 = internal::ExactArea(reachable);
  Region all;
  for (int p = 0; p < passes; ++p) {
    const Region covered =
        internal::Intersection(internal::Union(swept[static_cast<size_t>(p)]), reachable);
    const double area = internal::ExactArea(covered);
    report.passes.push_back(
        {p, area, report.reachable_area_m2 > 0 ? area / report.reachable_area_m2 : 0.0});
    all.insert(all.end(), covered.begin(), covered.end());
  }
  const Region covered_all = internal::Union(all);
  report.covered_area_m2 = internal::ExactArea(covered_all);
  report.coverage_ratio =
      report.reachable_area_m2 > 0 ? report.covered_area_m2 / report.reachable_area_m2 : 0.0;
  report.uncovered = internal::Difference(reachable, covered_all);
  report.uncovered_area_m2 = internal::ExactArea(report.uncovered);
  return report;
}

}  // namespace trowel::coverage
