#include "coverage/decomposition.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "coverage/internal/cgal_ops.h"

namespace trowel::coverage {
namespace {

constexpr size_t kNone = static_cast<size_t>(-1);

// One trapezoid of the vertical decomposition, in the frame where lanes run along +y.
struct Face {
  double x_min = 0.0, x_max = 0.0;
  // Lowest and highest point of its left side (x = x_min) and right side (x = x_max).
  double left_low = 1e300, left_high = -1e300, right_low = 1e300, right_high = -1e300;
  std::vector<size_t> left, right;    // neighbouring faces across each side
  size_t prev = kNone, next = kNone;  // the faces it is merged with, left and right
};

Face MakeFace(const Ring& ring, double tolerance) {
  Face f;
  const Box2 box = Bounds(ring);
  f.x_min = box.min_x_m;
  f.x_max = box.max_x_m;
  for (const Point2& p : ring.points) {
    if (std::fabs(p.x_m - f.x_min) <= tolerance) {
      f.left_low = std::min(f.left_low, p.y_m);
      f.left_high = std::max(f.left_high, p.y_m);
    }
    if (std::fabs(p.x_m - f.x_max) <= tolerance) {
      f.right_low = std::min(f.right_low, p.y_m);
      f.right_high = std::max(f.right_high, p.y_m);
    }
  }
  return f;
}

struct Chain {
  size_t head = kNone, tail = kNone;
  double width = 0.0;
};

std::vector<Chain> Chains(const std::vector<Face>& faces) {
  std::vector<Chain> chains;
  for (size_t f = 0; f < faces.size(); ++f) {
    if (faces[f].prev != kNone) continue;
    Chain chain;
    chain.head = chain.tail = f;
    while (faces[chain.tail].next != kNone) chain.tail = faces[chain.tail].next;
    chain.width = faces[chain.tail].x_max - faces[f].x_min;
    chains.push_back(chain);
  }
  return chains;
}

// Merges chains narrower than `min_width` into a neighbour while the union keeps one slice
// interval everywhere. A thin chain joins the neighbour its whole side borders (its only
// neighbour on that side), so that neighbour's outermost lane, shifted onto the thin chain,
// covers it. Thinnest first.
void MergeThinChains(std::vector<Face>* faces, double min_width) {
  auto& f = *faces;
  while (true) {
    const std::vector<Chain> chains = Chains(f);
    std::vector<size_t> chain_of_head(f.size(), kNone);
    for (size_t c = 0; c < chains.size(); ++c) chain_of_head[chains[c].head] = c;
    size_t best_tail = kNone, best_head = kNone;
    double best_width = min_width;
    for (const Chain& x : chains) {
      const Face& tail = f[x.tail];
      for (size_t s : tail.right) {
        if (f[s].prev != kNone || chain_of_head[s] == kNone) continue;
        const Chain& y = chains[chain_of_head[s]];
        if (y.head == x.head) continue;
        const bool y_into_x = y.width < best_width && f[s].left.size() == 1;
        const bool x_into_y = x.width < best_width && tail.right.size() == 1;
        if (y_into_x || x_into_y) {
          best_width = std::min(y_into_x ? y.width : 1e300, x_into_y ? x.width : 1e300);
          best_tail = x.tail;
          best_head = s;
        }
      }
    }
    if (best_tail == kNone) return;
    f[best_tail].next = best_head;
    f[best_head].prev = best_tail;
  }
}

// The vertical decomposition of internal::VerticalDecomposition in doubles. Between two
// consecutive vertex abscissae no edge ends, so a slab of the plane meets the polygon in intervals
// each bounded below and above by one edge; walls stand at every vertex, so a trapezoid runs on
// into the next slab exactly while the same two edges bound it there (a vertex between them
// would start or end an edge inside it). Polygons are decomposed one at a time, as CGAL does.
std::vector<Ring> SweptTrapezoids(const Region& region) {
  struct Edge {
    Point2 a, b;  // a.x_m < b.x_m
    double YAt(double x) const {
      if (x == a.x_m) return a.y_m;
      if (x == b.x_m) return b.y_m;
      return a.y_m + (b.y_m - a.y_m) * ((x - a.x_m) / (b.x_m - a.x_m));
    }
  };
  std::vector<Ring> faces;
  for (const PolygonWithHoles& polygon : region) {
    if (polygon.outer.points.size() < 3) continue;
    std::vector<Edge> edges;
    std::vector<double> xs;
    auto add = [&](const Ring& ring) {
      const auto& p = ring.points;
      if (p.size() < 3) return;
      for (size_t i = 0; i < p.size(); ++i) {
        Point2 a = p[i], b = p[(i + 1) % p.size()];
        xs.push_back(a.x_m);
        if (a.x_m == b.x_m) continue;  // a vertical edge spans no slab
        if (a.x_m > b.x_m) std::swap(a, b);
        edges.push_back({a, b});
      }
    };
    add(polygon.outer);
    for (const Ring& hole : polygon.holes) add(hole);
    std::sort(xs.begin(), xs.end());
    xs.erase(std::unique(xs.begin(), xs.end()), xs.end());

    // A trapezoid still open at the current slab: its lower and upper edge and where it began.
    struct Open {
      size_t low, high;
      double x_min;
    };
    auto close = [&](const Open& o, double x_max) {
      const Edge &low = edges[o.low], &high = edges[o.high];
      Ring ring;
      ring.points.push_back({o.x_min, low.YAt(o.x_min)});
      ring.points.push_back({x_max, low.YAt(x_max)});
      const Point2 upper_right{x_max, high.YAt(x_max)};
      const Point2 upper_left{o.x_min, high.YAt(o.x_min)};
      if (upper_right.y_m != ring.points.back().y_m) ring.points.push_back(upper_right);
      if (upper_left.y_m != ring.points.front().y_m) ring.points.push_back(upper_left);
      faces.push_back(ring);
    };
    std::vector<Open> open, next;
    std::vector<std::pair<double, size_t>> crossing;
    for (size_t s = 0; s + 1 < xs.size(); ++s) {
      const double x0 = xs[s], x1 = xs[s + 1], mid = 0.5 * (x0 + x1);
      crossing.clear();
      for (size_t e = 0; e < edges.size(); ++e)
        if (edges[e].a.x_m <= x0 && edges[e].b.x_m >= x1)
          crossing.push_back({edges[e].YAt(mid), e});
      std::sort(crossing.begin(), crossing.end());
      next.clear();
      for (size_t k = 0; k + 1 < crossing.size(); k += 2) {
        const size_t low = crossing[k].second, high = crossing[k + 1].second;
        auto same = std::find_if(open.begin(), open.end(),
                                 [&](const Open& o) { return o.low == low && o.high == high; });
        if (same != open.end()) {
          next.push_back(*same);
          open.erase(same);
        } else {
          next.push_back({low, high, x0});
        }
      }
      for (const Open& o : open) close(o, x0);
      std::swap(open, next);
    }
    for (const Open& o : open) close(o, xs.back());
  }
  return faces;
}

}  // namespace

Decomposition DecomposeRegion(const Region& region, double sweep_angle_rad,
                              const DecompositionOptions& options) {
  Decomposition out;
  out.sweep_angle_rad = sweep_angle_rad;
  // Turn the lane direction onto +y: CGAL's walls are vertical, and walls are slices.
  const double to_frame = M_PI / 2.0 - sweep_angle_rad;
  const Region rotated = Rotate(region, to_frame);
  const std::vector<Ring> rings =
      options.exact ? internal::VerticalDecomposition(rotated) : SweptTrapezoids(rotated);
  if (rings.empty()) return out;

  const Box2 box = Bounds(rotated);
  const double scale = std::max({1.0, std::fabs(box.min_x_m), std::fabs(box.max_x_m),
                                 std::fabs(box.min_y_m), std::fabs(box.max_y_m)});
  const double tolerance = 1e-9 * scale;

  std::vector<Face> faces;
  faces.reserve(rings.size());
  for (const Ring& ring : rings) {
    // CGAL also reports the walls themselves as zero-width faces: they are not cells.
    Face face = MakeFace(ring, tolerance);
    if (face.x_max - face.x_min > tolerance) faces.push_back(face);
  }

  // Neighbours across walls: a right side and a left side at the same x whose y-ranges overlap
  // by more than a point.
  std::vector<size_t> by_left(faces.size());
  std::iota(by_left.begin(), by_left.end(), 0);
  std::sort(by_left.begin(), by_left.end(),
            [&](size_t a, size_t b) { return faces[a].x_min < faces[b].x_min; });
  for (size_t a = 0; a < faces.size(); ++a) {
    Face& fa = faces[a];
    auto it = std::lower_bound(by_left.begin(), by_left.end(), fa.x_max - tolerance,
                               [&](size_t i, double x) { return faces[i].x_min < x; });
    for (; it != by_left.end() && faces[*it].x_min <= fa.x_max + tolerance; ++it) {
      Face& fb = faces[*it];
      const double overlap =
          std::min(fa.right_high, fb.left_high) - std::max(fa.right_low, fb.left_low);
      if (*it != a && overlap > tolerance) {
        fa.right.push_back(*it);
        fb.left.push_back(a);
      }
    }
  }

  // Choset's cells: a wall disappears when the faces on its two sides see only each other.
  for (size_t a = 0; a < faces.size(); ++a) {
    if (faces[a].right.size() == 1 && faces[faces[a].right[0]].left.size() == 1) {
      faces[a].next = faces[a].right[0];
      faces[faces[a].right[0]].prev = a;
    }
  }
  if (options.merge_below_width_m > 0.0) MergeThinChains(&faces, options.merge_below_width_m);

  struct Built {
    Ring ring;  // in the frame
    double x_min = 0.0, y_min = 0.0;
    std::vector<size_t> neighbours;  // chain indices
  };
  std::vector<Built> built;
  std::vector<size_t> chain_of(faces.size(), kNone);
  for (const Chain& chain : Chains(faces)) {
    // The chain's faces meet wall to wall, left to right, so its boundary is their bottom sides
    // left to right then their top sides right to left; it steps along a wall where two faces'
    // sides differ (a vertical edge of the region, or another cell beyond the wall).
    Ring ring;
    for (size_t f = chain.head; f != kNone; f = faces[f].next) {
      chain_of[f] = built.size();
      ring.points.push_back({faces[f].x_min, faces[f].left_low});
      ring.points.push_back({faces[f].x_max, faces[f].right_low});
    }
    for (size_t f = chain.tail; f != kNone; f = faces[f].prev) {
      ring.points.push_back({faces[f].x_max, faces[f].right_high});
      ring.points.push_back({faces[f].x_min, faces[f].left_high});
    }
    Built b;
    b.ring = Simplified(ring, tolerance);
    const Box2 cb = Bounds(b.ring);
    b.x_min = cb.min_x_m;
    b.y_min = cb.min_y_m;
    built.push_back(b);
  }
  for (size_t a = 0; a < faces.size(); ++a) {
    for (size_t other : faces[a].right) {
      const size_t ga = chain_of[a], gb = chain_of[other];
      if (ga == gb) continue;
      built[ga].neighbours.push_back(gb);
      built[gb].neighbours.push_back(ga);
    }
  }

  std::vector<size_t> order(built.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (built[a].x_min != built[b].x_min) return built[a].x_min < built[b].x_min;
    return built[a].y_min < built[b].y_min;
  });
  std::vector<int> id_of(built.size());
  for (size_t i = 0; i < order.size(); ++i) id_of[order[i]] = static_cast<int>(i);
  for (size_t i = 0; i < order.size(); ++i) {
    const Built& b = built[order[i]];
    Cell cell;
    cell.id = static_cast<int>(i);
    cell.boundary = Rotate(b.ring, -to_frame);
    cell.area_m2 = std::fabs(SignedArea(cell.boundary));
    for (size_t g : b.neighbours) cell.neighbours.push_back(id_of[g]);
    std::sort(cell.neighbours.begin(), cell.neighbours.end());
    cell.neighbours.erase(std::unique(cell.neighbours.begin(), cell.neighbours.end()),
                          cell.neighbours.end());
    out.cells.push_back(cell);
  }
  return out;
}

double SumOfAltitudes_m(const Region& region, double sweep_angle_rad) {
  // Normal to the lanes: the direction in which the sweep advances.
  const double nx = -std::sin(sweep_angle_rad), ny = std::cos(sweep_angle_rad);
  double total = 0.0;
  auto add = [&](const Ring& ring) {
    const auto& p = ring.points;
    for (size_t i = 0; i < p.size(); ++i) {
      const Point2& a = p[i];
      const Point2& b = p[(i + 1) % p.size()];
      total += std::fabs((b.x_m - a.x_m) * nx + (b.y_m - a.y_m) * ny);
    }
  };
  for (const PolygonWithHoles& polygon : region) {
    add(polygon.outer);
    for (const Ring& hole : polygon.holes) add(hole);
  }
  return 0.5 * total;
}

}  // namespace trowel::coverage
