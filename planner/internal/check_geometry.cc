#include "planner/internal/check_geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dynamics/steady_state.h"

namespace trowel::planner::check_geometry {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double Cross(Point2 o, Point2 p, Point2 q) {
  return (p.x_m - o.x_m) * (q.y_m - o.y_m) - (p.y_m - o.y_m) * (q.x_m - o.x_m);
}

std::string ObstacleLabel(const coverage::Obstacle& o, size_t index) {
  std::string label = "obstacle " + std::to_string(o.feature_index >= 0 ? o.feature_index
                                                                        : static_cast<int>(index));
  if (!o.name.empty()) label += " (\"" + o.name + "\")";
  return label;
}

// Rows whose y lies in [lo, hi], as [first, last] (first > last when none).
std::pair<int, int> RowsWithin(const RowGrid& grid, double lo, double hi) {
  const double a = std::ceil((lo - grid.y0_m) / grid.h_m - 0.5);
  const double b = std::floor((hi - grid.y0_m) / grid.h_m - 0.5);
  const int first = static_cast<int>(std::max(0.0, a));
  const int last = static_cast<int>(std::min(static_cast<double>(grid.count - 1), b));
  return {first, last};
}

// Crossings of a ring's edges with the rows, half-open in y (an edge counts on rows with
// min y <= y < max y), so that a vertex on a row is counted once or twice as even-odd needs.
void AddCrossings(const std::vector<Point2>& ring, const RowGrid& grid, int row_offset,
                  std::vector<std::vector<double>>* crossings) {
  const size_t n = ring.size();
  for (size_t e = 0; e < n; ++e) {
    const Point2 a = ring[e], b = ring[(e + 1) % n];
    if (a.y_m == b.y_m) continue;
    const auto [first, last] =
        RowsWithin(grid, std::min(a.y_m, b.y_m) - grid.h_m, std::max(a.y_m, b.y_m) + grid.h_m);
    for (int i = first; i <= last; ++i) {
      const double y = grid.Y(i);
      if ((a.y_m > y) == (b.y_m > y)) continue;
      const double x = a.x_m + (y - a.y_m) * (b.x_m - a.x_m) / (b.y_m - a.y_m);
      const int slot = i - row_offset;
      if (slot >= 0 && slot < static_cast<int>(crossings->size())) (*crossings)[slot].push_back(x);
    }
  }
}

Intervals PairUp(std::vector<double>* xs) {
  std::sort(xs->begin(), xs->end());
  Intervals out;
  for (size_t k = 0; k + 1 < xs->size(); k += 2) out.push_back({(*xs)[k], (*xs)[k + 1]});
  return out;
}

// Adds v to the normalised set u, keeping it normalised.
void Insert(Intervals* u, Interval v) {
  auto it = std::lower_bound(u->begin(), u->end(), v.lo,
                             [](const Interval& i, double lo) { return i.hi < lo; });
  if (it != u->end() && it->lo <= v.lo && it->hi >= v.hi) return;  // already inside
  auto end = it;
  while (end != u->end() && end->lo <= v.hi) {
    v.lo = std::min(v.lo, end->lo);
    v.hi = std::max(v.hi, end->hi);
    ++end;
  }
  it = u->erase(it, end);
  u->insert(it, v);
}

bool SameSet(const Intervals& a, const Intervals& b) {
  if (a.size() != b.size()) return false;
  for (size_t k = 0; k < a.size(); ++k)
    if (a[k].lo != b[k].lo || a[k].hi != b[k].hi) return false;
  return true;
}

}  // namespace

double PointSegmentDistance(Point2 p, Point2 a, Point2 b) {
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
  const double len2 = dx * dx + dy * dy;
  double t = 0.0;
  if (len2 > 0.0) t = std::clamp(((p.x_m - a.x_m) * dx + (p.y_m - a.y_m) * dy) / len2, 0.0, 1.0);
  return std::hypot(p.x_m - (a.x_m + t * dx), p.y_m - (a.y_m + t * dy));
}

double SegmentSegmentDistance(Point2 a, Point2 b, Point2 c, Point2 d) {
  const double d1 = Cross(c, d, a), d2 = Cross(c, d, b), d3 = Cross(a, b, c), d4 = Cross(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return 0.0;
  return std::min({PointSegmentDistance(a, c, d), PointSegmentDistance(b, c, d),
                   PointSegmentDistance(c, a, b), PointSegmentDistance(d, a, b)});
}

double WrapAngle(double angle_rad) { return std::remainder(angle_rad, 2.0 * M_PI); }

bool RingContains(const std::vector<Point2>& ring, Point2 p) {
  bool inside = false;
  const size_t n = ring.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Point2 a = ring[i], b = ring[j];
    if ((a.y_m > p.y_m) != (b.y_m > p.y_m) &&
        p.x_m < a.x_m + (p.y_m - a.y_m) * (b.x_m - a.x_m) / (b.y_m - a.y_m))
      inside = !inside;
  }
  return inside;
}

// ---- SiteOutline ----

SiteOutline::SiteOutline(const coverage::Site& site) {
  min_x_ = min_y_ = kInf;
  max_x_ = max_y_ = -kInf;
  auto grow = [&](Point2 p, double by) {
    min_x_ = std::min(min_x_, p.x_m - by);
    min_y_ = std::min(min_y_, p.y_m - by);
    max_x_ = std::max(max_x_, p.x_m + by);
    max_y_ = std::max(max_y_, p.y_m + by);
  };
  auto add_ring = [&](const std::vector<Point2>& ring, double extra, int feature) {
    for (size_t i = 0; i < ring.size(); ++i) {
      edges_.push_back({ring[i], ring[(i + 1) % ring.size()], extra, feature});
      grow(ring[i], extra);
    }
  };
  labels_.push_back("the slab edge");
  kinds_.push_back(Kind::kPour);
  pour_rings_.push_back(site.pour.outer.points);
  add_ring(site.pour.outer.points, 0.0, 0);
  for (size_t h = 0; h < site.pour.holes.size(); ++h) {
    const int feature = static_cast<int>(labels_.size());
    labels_.push_back("blockout " + std::to_string(h));
    kinds_.push_back(Kind::kBlockout);
    pour_rings_.push_back(site.pour.holes[h].points);
    add_ring(site.pour.holes[h].points, 0.0, feature);
  }
  for (size_t i = 0; i < site.obstacles.size(); ++i) {
    const coverage::Obstacle& o = site.obstacles[i];
    const int feature = static_cast<int>(labels_.size());
    labels_.push_back(ObstacleLabel(o, i));
    const double clearance = std::max(0.0, o.clearance_m);
    if (o.is_circle()) {
      kinds_.push_back(Kind::kCircleObstacle);
      circles_.push_back({o.centre, o.radius_m + clearance, feature, o.radius_m});
      grow(o.centre, o.radius_m + clearance);
    } else {
      kinds_.push_back(Kind::kPolygonObstacle);
      obstacle_rings_.push_back(o.polygon.outer.points);
      obstacle_ring_features_.push_back(feature);
      add_ring(o.polygon.outer.points, clearance, feature);
    }
  }
  if (!(min_x_ <= max_x_)) min_x_ = min_y_ = max_x_ = max_y_ = 0.0;
}

// ---- Contact ----

ContactGeometry::ContactGeometry(const SiteOutline& site, double disc_radius_m)
    : site_(site), radius_m_(disc_radius_m) {
  double max_extra = 0.0;
  for (const auto& e : site.edges()) max_extra = std::max(max_extra, e.extra_m);
  reach_m_ = radius_m_ + max_extra;
  x0_ = site.min_x();
  y0_ = site.min_y();
  const double w = site.max_x() - x0_, h = site.max_y() - y0_;
  // About 1 m cells, at most 512 a side (a 1000 m site gets 2 m cells).
  cell_m_ = std::max({1.0, w / 512.0, h / 512.0});
  nx_ = static_cast<long>(std::floor(w / cell_m_)) + 1;
  ny_ = static_cast<long>(std::floor(h / cell_m_)) + 1;
  cells_.assign(static_cast<size_t>(nx_ * ny_), {});
  auto add = [&](double xa, double ya, double xb, double yb, int item) {
    for (long gx = CellX(xa); gx <= CellX(xb); ++gx)
      for (long gy = CellY(ya); gy <= CellY(yb); ++gy)
        cells_[static_cast<size_t>(gy * nx_ + gx)].push_back(item);
  };
  for (size_t i = 0; i < site.edges().size(); ++i) {
    const auto& e = site.edges()[i];
    add(std::min(e.a.x_m, e.b.x_m), std::min(e.a.y_m, e.b.y_m), std::max(e.a.x_m, e.b.x_m),
        std::max(e.a.y_m, e.b.y_m), static_cast<int>(i));
  }
  for (size_t i = 0; i < site.circles().size(); ++i) {
    const auto& c = site.circles()[i];
    add(c.centre.x_m - c.radius_m, c.centre.y_m - c.radius_m, c.centre.x_m + c.radius_m,
        c.centre.y_m + c.radius_m, -1 - static_cast<int>(i));
  }
}

long ContactGeometry::CellX(double x) const {
  return std::clamp(static_cast<long>(std::floor(std::clamp((x - x0_) / cell_m_, -1.0, 1e6))), 0L,
                    nx_ - 1);
}
long ContactGeometry::CellY(double y) const {
  return std::clamp(static_cast<long>(std::floor(std::clamp((y - y0_) / cell_m_, -1.0, 1e6))), 0L,
                    ny_ - 1);
}

int ContactGeometry::FeatureContaining(Point2 p) const {
  const auto& rings = site_.pour_rings();
  if (rings.empty() || !RingContains(rings[0], p)) return 0;
  for (size_t h = 1; h < rings.size(); ++h)
    if (RingContains(rings[h], p)) return static_cast<int>(h);
  for (size_t k = 0; k < site_.obstacle_rings().size(); ++k)
    if (RingContains(site_.obstacle_rings()[k], p)) return site_.obstacle_ring_features()[k];
  return -1;
}

ContactGeometry::Clearance ContactGeometry::Judge(Point2 a, Point2 b, bool a_in_free,
                                                  bool* b_in_free) const {
  Clearance best{kInf, -1};
  double nearest_edge = kInf;  // raw distance from the centre's path to any edge
  const long x0 = CellX(std::min(a.x_m, b.x_m) - reach_m_);
  const long x1 = CellX(std::max(a.x_m, b.x_m) + reach_m_);
  const long y0 = CellY(std::min(a.y_m, b.y_m) - reach_m_);
  const long y1 = CellY(std::max(a.y_m, b.y_m) + reach_m_);
  for (long gy = y0; gy <= y1; ++gy)
    for (long gx = x0; gx <= x1; ++gx)
      for (int item : cells_[static_cast<size_t>(gy * nx_ + gx)]) {
        double clearance;
        int feature;
        if (item >= 0) {
          const auto& e = site_.edges()[static_cast<size_t>(item)];
          const double d = SegmentSegmentDistance(a, b, e.a, e.b);
          nearest_edge = std::min(nearest_edge, d);
          clearance = d - radius_m_ - e.extra_m;
          feature = e.feature;
        } else {
          const auto& c = site_.circles()[static_cast<size_t>(-1 - item)];
          clearance = PointSegmentDistance(c.centre, a, b) - radius_m_ - c.radius_m;
          feature = c.feature;
        }
        if (clearance < best.clearance_m) best = {clearance, feature};
      }
  // A path that crosses no edge stays on the side it started on.
  if (a_in_free && nearest_edge > 0.0) {
    *b_in_free = true;
    return best;
  }
  const int inside = FeatureContaining(b);
  *b_in_free = inside < 0;
  if (inside >= 0) {
    double depth = kInf;
    for (const auto& e : site_.edges())
      if (e.feature == inside) depth = std::min(depth, PointSegmentDistance(b, e.a, e.b));
    if (!std::isfinite(depth)) depth = 0.0;
    best = {-(radius_m_ + depth), inside};
  }
  return best;
}

// ---- Rows ----

void Normalize(Intervals* v) {
  v->erase(std::remove_if(v->begin(), v->end(), [](const Interval& i) { return !(i.hi > i.lo); }),
           v->end());
  std::sort(v->begin(), v->end(), [](const Interval& p, const Interval& q) { return p.lo < q.lo; });
  size_t out = 0;
  for (size_t k = 0; k < v->size(); ++k) {
    if (out > 0 && (*v)[k].lo <= (*v)[out - 1].hi) {
      (*v)[out - 1].hi = std::max((*v)[out - 1].hi, (*v)[k].hi);
    } else {
      (*v)[out++] = (*v)[k];
    }
  }
  v->resize(out);
}

Intervals Intersection(const Intervals& a, const Intervals& b) {
  Intervals out;
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const double lo = std::max(a[i].lo, b[j].lo), hi = std::min(a[i].hi, b[j].hi);
    if (hi > lo) out.push_back({lo, hi});
    if (a[i].hi < b[j].hi)
      ++i;
    else
      ++j;
  }
  return out;
}

Intervals Difference(const Intervals& a, const Intervals& b) {
  Intervals out;
  size_t j = 0;
  for (const Interval& piece : a) {
    double lo = piece.lo;
    while (j < b.size() && b[j].hi <= lo) ++j;
    size_t k = j;
    while (k < b.size() && b[k].lo < piece.hi) {
      if (b[k].lo > lo) out.push_back({lo, b[k].lo});
      lo = std::max(lo, b[k].hi);
      if (b[k].hi >= piece.hi) break;
      ++k;
    }
    if (piece.hi > lo) out.push_back({lo, piece.hi});
  }
  return out;
}

double Length(const Intervals& v) {
  double sum = 0.0;
  for (const Interval& i : v) sum += i.hi - i.lo;
  return sum;
}

bool DiscChord(Point2 c, double r, double y, Interval* out) {
  const double dy = y - c.y_m;
  const double s = r * r - dy * dy;
  if (!(s >= 0.0)) return false;
  const double w = std::sqrt(s);
  *out = {c.x_m - w, c.x_m + w};
  return true;
}

bool CapsuleChord(Point2 a, Point2 b, double r, double y, Interval* out) {
  double lo = kInf, hi = -kInf;
  Interval chord;
  if (DiscChord(a, r, y, &chord)) lo = chord.lo, hi = chord.hi;
  if (DiscChord(b, r, y, &chord)) lo = std::min(lo, chord.lo), hi = std::max(hi, chord.hi);
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m, len = std::hypot(dx, dy);
  if (len > 0.0) {
    // The rectangle between the two discs: |(p − a)·n| <= r and 0 <= (p − a)·u <= len on the
    // line p = (x, y), each a linear condition on x.
    const double ux = dx / len, uy = dy / len, nx = -uy, ny = ux;
    double xlo = -kInf, xhi = kInf;
    auto slab = [&](double alpha, double beta, double low, double high) {
      // low <= alpha·(x − a.x) + beta <= high
      if (alpha == 0.0) {
        if (beta < low || beta > high) xlo = kInf;
        return;
      }
      double p = (low - beta) / alpha, q = (high - beta) / alpha;
      if (p > q) std::swap(p, q);
      xlo = std::max(xlo, p);
      xhi = std::min(xhi, q);
    };
    const double ry = y - a.y_m;
    slab(nx, ry * ny, -r, r);
    slab(ux, ry * uy, 0.0, len);
    if (xhi >= xlo) {
      lo = std::min(lo, a.x_m + xlo);
      hi = std::max(hi, a.x_m + xhi);
    }
  }
  if (!(hi >= lo)) return false;
  *out = {lo, hi};
  return true;
}

RowGrid GridOver(double min_y, double max_y, double h_m, int max_rows) {
  RowGrid grid;
  grid.y0_m = min_y;
  const double height = std::max(0.0, max_y - min_y);
  grid.h_m = std::max(h_m, height / std::max(1, max_rows));
  grid.count = height > 0.0 ? static_cast<int>(std::ceil(height / grid.h_m - 1e-9)) : 0;
  return grid;
}

std::vector<Intervals> PolygonRows(const std::vector<std::vector<Point2>>& rings,
                                   const RowGrid& grid) {
  std::vector<std::vector<double>> crossings(static_cast<size_t>(grid.count));
  for (const auto& ring : rings) AddCrossings(ring, grid, 0, &crossings);
  std::vector<Intervals> rows(static_cast<size_t>(grid.count));
  for (size_t i = 0; i < rows.size(); ++i) rows[i] = PairUp(&crossings[i]);
  return rows;
}

std::vector<Intervals> FreeRows(const SiteOutline& site, const RowGrid& grid, double shrink_m) {
  std::vector<Intervals> rows = PolygonRows(site.pour_rings(), grid);
  std::vector<Intervals> cuts(rows.size());
  // Polygon obstacles, each read even-odd on its own (two may overlap).
  for (const auto& ring : site.obstacle_rings()) {
    double lo = kInf, hi = -kInf;
    for (const Point2& p : ring) lo = std::min(lo, p.y_m), hi = std::max(hi, p.y_m);
    const auto [first, last] = RowsWithin(grid, lo, hi);
    if (first > last) continue;
    std::vector<std::vector<double>> crossings(static_cast<size_t>(last - first + 1));
    AddCrossings(ring, grid, first, &crossings);
    for (int i = first; i <= last; ++i)
      for (const Interval& piece : PairUp(&crossings[static_cast<size_t>(i - first)]))
        cuts[static_cast<size_t>(i)].push_back(piece);
  }
  // What lies within the shrink (and an obstacle's clearance) of an edge.
  for (const auto& e : site.edges()) {
    const double r = shrink_m + e.extra_m;
    if (!(r > 0.0)) continue;
    const auto [first, last] =
        RowsWithin(grid, std::min(e.a.y_m, e.b.y_m) - r, std::max(e.a.y_m, e.b.y_m) + r);
    Interval chord;
    for (int i = first; i <= last; ++i)
      if (CapsuleChord(e.a, e.b, r, grid.Y(i), &chord))
        cuts[static_cast<size_t>(i)].push_back(chord);
  }
  for (const auto& c : site.circles()) {
    const double r = c.radius_m + shrink_m;
    const auto [first, last] = RowsWithin(grid, c.centre.y_m - r, c.centre.y_m + r);
    Interval chord;
    for (int i = first; i <= last; ++i)
      if (DiscChord(c.centre, r, grid.Y(i), &chord)) cuts[static_cast<size_t>(i)].push_back(chord);
  }
  for (size_t i = 0; i < rows.size(); ++i) {
    if (cuts[i].empty()) continue;
    Normalize(&cuts[i]);
    rows[i] = Difference(rows[i], cuts[i]);
  }
  return rows;
}

std::vector<Intervals> DilatedRows(const std::vector<Intervals>& rows, const RowGrid& grid,
                                   double radius_m) {
  const int n = static_cast<int>(rows.size());
  std::vector<Intervals> out(rows.size());
  if (n == 0) return out;
  const int reach = static_cast<int>(std::floor(radius_m / grid.h_m));
  std::vector<double> widen(static_cast<size_t>(reach + 1));
  for (int j = 0; j <= reach; ++j) {
    const double dy = j * grid.h_m;
    widen[static_cast<size_t>(j)] = std::sqrt(std::max(0.0, radius_m * radius_m - dy * dy));
  }
  // Rows equal to the row below them: such a row adds nothing beyond the nearer equal row.
  std::vector<char> same_as_below(rows.size(), 0);
  for (int i = 1; i < n; ++i)
    same_as_below[static_cast<size_t>(i)] =
        SameSet(rows[static_cast<size_t>(i)], rows[static_cast<size_t>(i - 1)]);
  for (int i = 0; i < n; ++i) {
    Intervals& u = out[static_cast<size_t>(i)];
    // Widest first (the nearest rows), so that most later intervals are already inside.
    for (int d = 0; d <= reach; ++d) {
      const double w = widen[static_cast<size_t>(d)];
      const int up = i + d, down = i - d;
      if (up < n && (d == 0 || !same_as_below[static_cast<size_t>(up)]))
        for (const Interval& v : rows[static_cast<size_t>(up)]) Insert(&u, {v.lo - w, v.hi + w});
      if (d > 0 && down >= 0 && !same_as_below[static_cast<size_t>(down + 1)])
        for (const Interval& v : rows[static_cast<size_t>(down)]) Insert(&u, {v.lo - w, v.hi + w});
    }
  }
  return out;
}

std::vector<Intervals> ReachableRows(const SiteOutline& site, const RowGrid& grid, double reach_m,
                                     double margin_m) {
  const std::vector<Intervals> admissible = FreeRows(site, grid, reach_m + margin_m);
  std::vector<Intervals> reachable = DilatedRows(admissible, grid, reach_m);
  const std::vector<Intervals> clip = FreeRows(site, grid, margin_m);
  for (size_t i = 0; i < reachable.size(); ++i) reachable[i] = Intersection(reachable[i], clip[i]);
  return reachable;
}

// ---- Swept footprint ----

CapsuleChain::CapsuleChain(double disc_radius_m, double max_deviation_m, std::vector<Capsule>* out)
    : radius_m_(disc_radius_m), max_dev_m_(max_deviation_m), out_(out) {}

void CapsuleChain::Restart(Point2 p, int pass) {
  Flush();
  started_ = true;
  pass_ = pass;
  start_ = end_ = p;
  max_r_ = 0.0;
  wedge_ = false;
  inner_.clear();
}

void CapsuleChain::Flush() {
  if (started_) Emit();
  started_ = false;
}

void CapsuleChain::Emit() {
  // The chain's centres, split where they deviate from a long chord (see the header).
  points_.clear();
  points_.push_back(start_);
  points_.insert(points_.end(), inner_.begin(), inner_.end());
  points_.push_back(end_);
  const double budget = max_dev_m_ * kLossLength_m;
  ranges_.clear();
  ranges_.push_back({0, points_.size() - 1});
  while (!ranges_.empty()) {
    const auto [i, j] = ranges_.back();
    ranges_.pop_back();
    double deviation = 0.0;
    size_t worst = i;
    for (size_t k = i + 1; k < j; ++k) {
      const double d = PointSegmentDistance(points_[k], points_[i], points_[j]);
      if (d > deviation) deviation = d, worst = k;
    }
    const double length =
        std::hypot(points_[j].x_m - points_[i].x_m, points_[j].y_m - points_[i].y_m);
    if (worst > i && deviation * length > budget) {
      ranges_.push_back({worst, j});  // the later half after the earlier, for the order
      ranges_.push_back({i, worst});
      continue;
    }
    out_->push_back({points_[i], points_[j], radius_m_ - deviation, pass_});
  }
  // The next chain starts where this one ends.
  start_ = end_;
  max_r_ = 0.0;
  wedge_ = false;
  inner_.clear();
}

void CapsuleChain::Add(Point2 p, int pass) {
  if (!started_) {
    Restart(p, pass);
    return;
  }
  if (pass != pass_) {
    Emit();  // the step to p is driven in the new pass
    pass_ = pass;
  }
  if (p.x_m == end_.x_m && p.y_m == end_.y_m) return;  // no move, nothing new swept
  for (int attempt = 0; attempt < 2; ++attempt) {
    const double vx = p.x_m - start_.x_m, vy = p.y_m - start_.y_m, r = std::hypot(vx, vy);
    // The chord must reach past every centre so far (so each projects onto it), and point
    // within every centre's allowed angle.
    bool fits = r >= max_r_ - 0.25 * max_dev_m_;
    double angle = 0.0, half = 0.0;
    if (r > max_dev_m_) {
      half = std::asin(max_dev_m_ / r);
      if (wedge_) {
        angle = std::atan2(ref_.x_m * vy - ref_.y_m * vx, ref_.x_m * vx + ref_.y_m * vy);
        fits = fits && angle >= lo_ && angle <= hi_;
      }
    }
    if (fits || attempt == 1) {
      if (end_.x_m != start_.x_m || end_.y_m != start_.y_m) inner_.push_back(end_);
      end_ = p;
      max_r_ = std::max(max_r_, r);
      if (r > max_dev_m_) {
        if (!wedge_) {
          wedge_ = true;
          ref_ = {vx / r, vy / r};
          lo_ = -half;
          hi_ = half;
        } else {
          lo_ = std::max(lo_, angle - half);
          hi_ = std::min(hi_, angle + half);
        }
      }
      return;
    }
    Emit();  // and try again from the last centre, where p always fits
  }
}

// ---- Coverage ----

namespace {

// Keeps the few widest uncovered runs, one per place (runs within 0.5 m in y whose x ranges
// overlap are one place).
void KeepWidest(std::vector<UncoveredRun>* kept, UncoveredRun run) {
  constexpr size_t kKeep = 3;
  const double width = run.x1_m - run.x0_m;
  if (kept->size() == kKeep && width <= kept->back().x1_m - kept->back().x0_m) return;
  for (auto it = kept->begin(); it != kept->end(); ++it)
    if (std::fabs(it->y_m - run.y_m) <= 0.5 && it->x0_m < run.x1_m && run.x0_m < it->x1_m) {
      if (width <= it->x1_m - it->x0_m) return;
      kept->erase(it);
      break;
    }
  kept->push_back(run);
  std::sort(kept->begin(), kept->end(), [](const UncoveredRun& p, const UncoveredRun& q) {
    return p.x1_m - p.x0_m > q.x1_m - q.x0_m;
  });
  if (kept->size() > kKeep) kept->pop_back();
}

}  // namespace

namespace {

// The capsules of one pass crossing the current row, kept in the order of their chords' left
// ends on the row before: rows change little from one to the next, so an insertion sort puts
// them in order again in about linear time.
struct ActiveSet {
  std::vector<size_t> capsules;
  std::vector<Interval> chords;

  // This row's chords of the capsules still crossing it, sorted and merged into *covered.
  void Chords(const std::vector<Capsule>& all, double y, Intervals* covered) {
    chords.clear();
    size_t kept = 0;
    for (size_t k = 0; k < capsules.size(); ++k) {
      const Capsule& c = all[capsules[k]];
      if (std::max(c.a.y_m, c.b.y_m) + c.radius_m < y) continue;  // passed: drop it
      Interval chord{kInf, kInf};
      if (!CapsuleChord(c.a, c.b, c.radius_m, y, &chord)) chord = {kInf, kInf};
      capsules[kept++] = capsules[k];
      chords.push_back(chord);
    }
    capsules.resize(kept);
    for (size_t k = 1; k < chords.size(); ++k) {
      const Interval chord = chords[k];
      const size_t capsule = capsules[k];
      size_t j = k;
      for (; j > 0 && chords[j - 1].lo > chord.lo; --j) {
        chords[j] = chords[j - 1];
        capsules[j] = capsules[j - 1];
      }
      chords[j] = chord;
      capsules[j] = capsule;
    }
    covered->clear();
    for (const Interval& chord : chords) {
      if (!(chord.hi > chord.lo) || !std::isfinite(chord.lo)) continue;
      if (!covered->empty() && chord.lo <= covered->back().hi)
        covered->back().hi = std::max(covered->back().hi, chord.hi);
      else
        covered->push_back(chord);
    }
  }
};

// Adds to *f what of `reach` the normalised `covered` covers and leaves, on row y.
void Tally(const Intervals& reach, const Intervals& covered, double y, double h, AreaFigures* f) {
  size_t j = 0;
  for (const Interval& piece : reach) {
    double lo = piece.lo;  // the part of the piece not yet accounted for starts here
    while (j < covered.size() && covered[j].hi <= lo) ++j;
    for (size_t k = j; k < covered.size() && covered[k].lo < piece.hi; ++k) {
      if (covered[k].lo > lo) {
        f->uncovered_area_m2 += (covered[k].lo - lo) * h;
        KeepWidest(&f->widest_gaps, {y, lo, covered[k].lo});
      }
      const double top = std::min(covered[k].hi, piece.hi);
      const double from = std::max(lo, covered[k].lo);
      if (top > from) f->covered_area_m2 += (top - from) * h;
      lo = std::max(lo, top);
      if (covered[k].hi >= piece.hi) break;
    }
    if (piece.hi > lo) {
      f->uncovered_area_m2 += (piece.hi - lo) * h;
      KeepWidest(&f->widest_gaps, {y, lo, piece.hi});
    }
  }
}

}  // namespace

CoverageFigures MeasureCoverage(const std::vector<Intervals>& reachable, const RowGrid& grid,
                                const std::vector<Capsule>& capsules, int passes,
                                const std::vector<Intervals>* covered_in_every_pass) {
  CoverageFigures figures;
  figures.passes.assign(static_cast<size_t>(std::max(0, passes)), {});
  std::vector<size_t> order(capsules.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  auto low = [&](size_t k) {
    return std::min(capsules[k].a.y_m, capsules[k].b.y_m) - capsules[k].radius_m;
  };
  std::sort(order.begin(), order.end(), [&](size_t p, size_t q) { return low(p) < low(q); });
  // One active set per pass, and one for capsules of passes beyond the plan's.
  std::vector<ActiveSet> active(figures.passes.size() + 1);
  std::vector<Intervals> covered(active.size());
  Intervals any;
  size_t next = 0;
  for (int i = 0; i < grid.count; ++i) {
    const double y = grid.Y(i);
    for (; next < order.size() && low(order[next]) <= y; ++next) {
      const int pass = capsules[order[next]].pass;
      const size_t set = pass >= 0 && pass < static_cast<int>(figures.passes.size())
                             ? static_cast<size_t>(pass)
                             : figures.passes.size();
      active[set].capsules.push_back(order[next]);
    }
    const Intervals& reach = reachable[static_cast<size_t>(i)];
    if (reach.empty()) continue;
    figures.reachable_area_m2 += Length(reach) * grid.h_m;
    any.clear();
    for (size_t p = 0; p < active.size(); ++p) {
      active[p].Chords(capsules, y, &covered[p]);
      if (covered_in_every_pass && p < figures.passes.size()) {
        const Intervals& done = (*covered_in_every_pass)[static_cast<size_t>(i)];
        covered[p].insert(covered[p].end(), done.begin(), done.end());
        Normalize(&covered[p]);
      }
      any.insert(any.end(), covered[p].begin(), covered[p].end());
      if (p < figures.passes.size()) Tally(reach, covered[p], y, grid.h_m, &figures.passes[p]);
    }
    Normalize(&any);
    Tally(reach, any, y, grid.h_m, &figures.overall);
  }
  auto ratio = [&](AreaFigures* f) {
    f->coverage_ratio =
        figures.reachable_area_m2 > 0.0 ? f->covered_area_m2 / figures.reachable_area_m2 : 0.0;
  };
  for (auto& f : figures.passes) ratio(&f);
  ratio(&figures.overall);
  return figures;
}

// The discs' sweep along logged poses: from one pose to the next of a pass the machine's pose is
// taken to move linearly in position and heading, so each disc's centre follows that path (laid
// in steps of at most kLoggedTurnStep_rad of heading: a log 0.1 s apart joined by straight chords
// would cut the rim of every turn in place short by a lens a few millimetres deep); nothing is
// swept across a gap: one the record marks, more than 1 s without a pose, or a step the machine
// could not have driven in the time (twice v_max, and 0.1 m), whatever the record says.
void SweepOfLoggedPoses(const dynamics::Machine& m, const std::vector<SweptPose>& logged,
                        double merge_deviation_m, std::vector<Capsule>* out) {
  constexpr double kLoggedTurnStep_rad = 0.02, kLoggedGap_s = 1.0;
  const double v_max = dynamics::MaxSpeed(m);
  CapsuleChain left(m.ring_outer_radius_m, merge_deviation_m, out),
      right(m.ring_outer_radius_m, merge_deviation_m, out);
  for (size_t i = 0; i < logged.size(); ++i) {
    const SweptPose& q = logged[i];
    const bool gap = i == 0 || q.after_gap || !(q.t_s - logged[i - 1].t_s > 0.0) ||
                     q.t_s - logged[i - 1].t_s > kLoggedGap_s ||
                     std::hypot(q.x_m - logged[i - 1].x_m, q.y_m - logged[i - 1].y_m) >
                         2.0 * v_max * (q.t_s - logged[i - 1].t_s) + 0.1;
    if (gap) {
      const auto discs = dynamics::DiscCentresAt(m, q.x_m, q.y_m, q.heading_rad);
      left.Restart({discs.left_x_m, discs.left_y_m}, q.pass);
      right.Restart({discs.right_x_m, discs.right_y_m}, q.pass);
      continue;
    }
    const SweptPose& a = logged[i - 1];
    const double turn = WrapAngle(q.heading_rad - a.heading_rad);
    const int steps =
        std::clamp(static_cast<int>(std::ceil(std::fabs(turn) / kLoggedTurnStep_rad)), 1, 400);
    for (int n = 1; n <= steps; ++n) {
      const double f = static_cast<double>(n) / steps;
      const auto discs = dynamics::DiscCentresAt(
          m, a.x_m + f * (q.x_m - a.x_m), a.y_m + f * (q.y_m - a.y_m), a.heading_rad + f * turn);
      left.Add({discs.left_x_m, discs.left_y_m}, q.pass);
      right.Add({discs.right_x_m, discs.right_y_m}, q.pass);
    }
  }
  left.Flush();
  right.Flush();
}

}  // namespace trowel::planner::check_geometry
