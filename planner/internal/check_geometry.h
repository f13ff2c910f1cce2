// The geometry `trowel check` judges plans with, kept apart from the planner's own.
//
// A check that measured a plan with the code that made it would repeat the planner's mistakes,
// so contact and coverage are computed here afresh: plain double arithmetic on the site's
// outline (no CGAL, nothing from coverage/ but its plain data types). That is why the check has
// its own point-segment and segment-segment distances, point-in-ring test and angle wrap below,
// alike in kind to coverage/geometry.h's DistanceToSegment, DistanceBetweenSegments, Contains and
// WrapAngle, which the planner uses: keep them apart, do not merge them into the planner's.
//
//  - Contact: distances from a disc's centre path (straight between simulator steps) to every
//    edge of the pour, its blockouts and the obstacles (each obstacle's edges carrying its
//    clearance), and to circular obstacles as circles; found through a uniform grid.
//  - Coverage, "row-exact scanline": the site is cut into horizontal rows `h` apart; on each row
//    every set is an exact union of x-intervals (chords of discs and capsules, crossings of
//    polygon edges), and an area is the sum over rows of interval length × h (the midpoint
//    rule in y, exact in x).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "coverage/geometry.h"
#include "coverage/site.h"
#include "dynamics/machine.h"

namespace trowel::planner::check_geometry {

using coverage::Point2;

// ---- Plain planar helpers ----

double PointSegmentDistance(Point2 p, Point2 a, Point2 b);
// Least distance between segments ab and cd (0 when they cross).
double SegmentSegmentDistance(Point2 a, Point2 b, Point2 c, Point2 d);
// Even-odd point-in-ring test (the ring stored open).
bool RingContains(const std::vector<Point2>& ring, Point2 p);
// The angle wrapped to [−π, π] (std::remainder: either end at an odd multiple of π).
double WrapAngle(double angle_rad);

// ---- The site as the check reads it ----

// The site's outline: every edge a disc must keep away from, and round obstacles as circles.
// Features are numbered: 0 the pour's outer ring, then its blockouts, then the obstacles.
class SiteOutline {
 public:
  explicit SiteOutline(const coverage::Site& site);

  struct Edge {
    Point2 a, b;
    double extra_m = 0.0;  // the distance it demands beyond touching (an obstacle's clearance)
    int feature = 0;
  };
  struct Circle {
    Point2 centre;
    double radius_m = 0.0;  // the obstacle's radius plus its clearance
    int feature = 0;
    double bare_radius_m = 0.0;  // the obstacle's own radius
  };
  enum class Kind { kPour, kBlockout, kPolygonObstacle, kCircleObstacle };

  const std::vector<Edge>& edges() const { return edges_; }
  const std::vector<Circle>& circles() const { return circles_; }
  // Rings of the pour (outer first, then blockouts), read even-odd.
  const std::vector<std::vector<Point2>>& pour_rings() const { return pour_rings_; }
  // Outer rings of the polygon obstacles (an obstacle's own holes are ignored: a disc inside
  // one could not have got there), and the feature each is.
  const std::vector<std::vector<Point2>>& obstacle_rings() const { return obstacle_rings_; }
  const std::vector<int>& obstacle_ring_features() const { return obstacle_ring_features_; }
  // "the slab edge", "blockout 2", `obstacle 7 ("C9")`.
  const std::string& Label(int feature) const { return labels_[feature]; }
  Kind KindOf(int feature) const { return kinds_[feature]; }
  double min_x() const { return min_x_; }
  double min_y() const { return min_y_; }
  double max_x() const { return max_x_; }
  double max_y() const { return max_y_; }

 private:
  std::vector<Edge> edges_;
  std::vector<Circle> circles_;
  std::vector<std::vector<Point2>> pour_rings_, obstacle_rings_;
  std::vector<int> obstacle_ring_features_;
  std::vector<std::string> labels_;
  std::vector<Kind> kinds_;
  double min_x_ = 0.0, min_y_ = 0.0, max_x_ = 0.0, max_y_ = 0.0;
};

// ---- Contact ----

// How close a disc comes to the site's boundaries as its centre moves straight from a to b.
class ContactGeometry {
 public:
  ContactGeometry(const SiteOutline& site, double disc_radius_m);

  struct Clearance {
    // Least distance from the disc's rim to any boundary (an obstacle's grown by its
    // clearance); negative: overlap by that much. +inf when nothing is within reach.
    double clearance_m = 0.0;
    int feature = -1;  // the boundary it is to, -1 when nothing is within reach
  };
  // The move's least clearance to edges and circles near it; and, where the centre at b is off
  // the slab, in a blockout or in an obstacle, that feature with clearance −(R2 + how deep).
  // `a_in_free` says whether a was known to be clear of all that (the first call passes false);
  // *b_in_free is set for the next call.
  Clearance Judge(Point2 a, Point2 b, bool a_in_free, bool* b_in_free) const;

  // The feature a point is inside of (off the slab counts as the pour), or -1 when it is on
  // the slab, in no blockout and in no obstacle polygon.
  int FeatureContaining(Point2 p) const;

 private:
  long CellX(double x) const;
  long CellY(double y) const;

  const SiteOutline& site_;
  double radius_m_;
  double reach_m_;  // radius plus the largest clearance an edge demands
  double cell_m_ = 1.0;
  double x0_ = 0.0, y0_ = 0.0;
  long nx_ = 1, ny_ = 1;
  // Per grid cell, the edges (index) and circles (−1 − index) whose box touches it.
  std::vector<std::vector<int>> cells_;
};

// ---- Rows ----

struct Interval {
  double lo = 0.0, hi = 0.0;
};
// A row's set: intervals sorted by lo, disjoint.
using Intervals = std::vector<Interval>;

// Sorts and merges overlapping or touching intervals, dropping empty ones.
void Normalize(Intervals* v);
// Of two normalised sets.
Intervals Intersection(const Intervals& a, const Intervals& b);
Intervals Difference(const Intervals& a, const Intervals& b);
double Length(const Intervals& v);

// The chord y = const of a disc, and of a capsule (the points within r of segment ab). False
// when the line misses it.
bool DiscChord(Point2 c, double r, double y, Interval* out);
bool CapsuleChord(Point2 a, Point2 b, double r, double y, Interval* out);

// Rows y_i = y0 + (i + ½) h, i = 0 .. count − 1: each stands for the band of height h about it.
struct RowGrid {
  double y0_m = 0.0;
  double h_m = 0.002;
  int count = 0;
  double Y(int i) const { return y0_m + (i + 0.5) * h_m; }
};
// Rows h apart over [min_y, max_y]; h grows where more than max_rows rows would be needed.
RowGrid GridOver(double min_y, double max_y, double h_m, int max_rows);

// A polygon (rings read even-odd) on the rows.
std::vector<Intervals> PolygonRows(const std::vector<std::vector<Point2>>& rings,
                                   const RowGrid& grid);

// The free space on the rows (on the pour, off its blockouts, off every obstacle grown by its
// clearance), less everything within `shrink_m` of what is not free: the points where a disc of
// radius shrink_m about them lies in the free space.
std::vector<Intervals> FreeRows(const SiteOutline& site, const RowGrid& grid, double shrink_m);

// The union of discs of `radius_m` about the points of `rows`, on the same rows. A disc's chord
// is taken only on rows about rows of the set: on row y, the union over rows y' within the
// radius of the set at y' widened by sqrt(r² − (y − y')²) on either side. So a set's extent in
// y is taken at the row spacing (a part between two rows is read from the nearer row's
// midpoint), which can only leave the result smaller than the exact dilation.
std::vector<Intervals> DilatedRows(const std::vector<Intervals>& rows, const RowGrid& grid,
                                   double radius_m);

// Where the machine can finish: reach ρ = L + R2 and margin m. Admissible centres
// A = FreeRows(ρ + m); reachable = DilatedRows(A, ρ) clipped to FreeRows(m), so the slab less
// the margin, less what no disc fitting there can reach.
std::vector<Intervals> ReachableRows(const SiteOutline& site, const RowGrid& grid, double reach_m,
                                     double margin_m);

// ---- Swept footprint ----

// A disc of radius_m swept along segment ab during one pass.
struct Capsule {
  Point2 a, b;
  double radius_m = 0.0;
  int pass = 0;
};

// Turns one disc's centres, step by step, into few capsules: consecutive centres of one pass are
// joined into one straight capsule while every centre in between stays within max_deviation_m
// of the chord. The capsule's radius is the disc's less the deviation actually found, so that it
// lies inside the union of the per-step capsules it replaces: every point of the chord has a
// point of the centres' polyline within that deviation (the polyline runs from one end of the
// chord to the other, so its projection covers the chord, and its distance to the chord's line
// is at most its vertices'). What that gives up is a strip of the deviation's width along the
// capsule, so a chord is split (at its farthest centre, as Douglas and Peucker simplify lines)
// until its deviation times its length is at most max_deviation_m × 5 cm: a turn's short chords
// keep up to the full deviation, a lane's long straight run next to none.
class CapsuleChain {
 public:
  CapsuleChain(double disc_radius_m, double max_deviation_m, std::vector<Capsule>* out);
  // The disc's centre after the next step, driven in `pass`.
  void Add(Point2 p, int pass);
  // Ends the chain (an end of the replay, or a position that cannot be trusted).
  void Flush();
  // Starts afresh from p (no capsule from the last point to p).
  void Restart(Point2 p, int pass);

 private:
  void Emit();

  double radius_m_, max_dev_m_;
  std::vector<Capsule>* out_;
  bool started_ = false;
  int pass_ = 0;
  Point2 start_, end_;
  double max_r_ = 0.0;
  bool wedge_ = false;          // whether a direction constraint has been set
  Point2 ref_;                  // unit reference direction of the wedge
  double lo_ = 0.0, hi_ = 0.0;  // allowed angles about ref_
  std::vector<Point2> inner_;   // centres between start and end
  static constexpr double kLossLength_m = 0.05;
  std::vector<Point2> points_;                     // for Emit
  std::vector<std::pair<size_t, size_t>> ranges_;  // for Emit
};

// A run of one row left uncovered.
struct UncoveredRun {
  double y_m = 0.0, x0_m = 0.0, x1_m = 0.0;
};

struct AreaFigures {
  double covered_area_m2 = 0.0;    // of the reachable rows
  double uncovered_area_m2 = 0.0;  // reachable less covered
  double coverage_ratio = 0.0;
  // The widest uncovered runs, at most a few, each from a different place.
  std::vector<UncoveredRun> widest_gaps;
};

struct CoverageFigures {
  double reachable_area_m2 = 0.0;
  std::vector<AreaFigures> passes;  // 0 .. passes − 1
  AreaFigures overall;              // covered by any capsule, whatever its pass
};

// Covered area of the `reachable` rows by the capsules, per pass (capsules with a pass outside
// 0 .. passes − 1 count only overall), and by `covered_in_every_pass` (rows of the same grid,
// finished in every pass), if given.
CoverageFigures MeasureCoverage(const std::vector<Intervals>& reachable, const RowGrid& grid,
                                const std::vector<Capsule>& capsules, int passes,
                                const std::vector<Intervals>* covered_in_every_pass = nullptr);

// ---- Sweep of poses ----

// A pose of the machine with the pass it drives in, and whether nothing was swept since the one
// before (a gap in a log, or a machine set down).
struct SweptPose {
  double t_s = 0.0, x_m = 0.0, y_m = 0.0, heading_rad = 0.0;
  int pass = 0;
  bool after_gap = false;
};

// The discs' sweep along poses: from one pose to the next the pose moves linearly in position
// and heading (laid in heading steps of at most 0.02 rad), nothing swept across a gap (marked,
// more than 1 s, or a step the machine could not drive in the time: twice v_max and 0.1 m).
void SweepOfLoggedPoses(const dynamics::Machine& m, const std::vector<SweptPose>& logged,
                        double merge_deviation_m, std::vector<Capsule>* out);

}  // namespace trowel::planner::check_geometry
