#include "coverage/sweep_direction.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "coverage/decomposition.h"

namespace trowel::coverage {
namespace {

double Normalised(double angle_rad) {
  double a = std::fmod(angle_rad, M_PI);
  if (a < 0) a += M_PI;
  if (a >= M_PI - 1e-12) a = 0.0;
  return a;
}

}  // namespace

SweepSearch BestSweepAngle(const Region& reachable, const Region& admissible_centres,
                           const Footprint& footprint, const LaneOptions& options,
                           const std::function<void()>& checkpoint) {
  std::string error;
  if (!footprint.IsValid(&error)) throw std::invalid_argument("BestSweepAngle: " + error);
  if (!options.IsValid(&error)) throw std::invalid_argument("BestSweepAngle: " + error);

  std::vector<double> angles;
  for (int k = 0; k < kSweepGridSteps; ++k) angles.push_back(k * M_PI / kSweepGridSteps);
  auto add_edges = [&](const Ring& ring) {
    const auto& p = ring.points;
    for (size_t i = 0; i < p.size(); ++i) {
      const Point2 a = p[i], b = p[(i + 1) % p.size()];
      if (std::hypot(b.x_m - a.x_m, b.y_m - a.y_m) >= footprint.swath_width_m())
        angles.push_back(Normalised(std::atan2(b.y_m - a.y_m, b.x_m - a.x_m)));
    }
  };
  for (const PolygonWithHoles& polygon : reachable) {
    add_edges(polygon.outer);
    for (const Ring& hole : polygon.holes) add_edges(hole);
  }
  // Directions closer than 0.5° (or across 0/π) are the same candidate; edges come first.
  std::vector<double> unique;
  const double same = 0.5 * M_PI / 180.0;
  for (auto it = angles.rbegin(); it != angles.rend(); ++it) {
    bool seen = false;
    for (double u : unique) {
      const double d = std::fabs(u - *it);
      seen = seen || d < same || M_PI - d < same;
    }
    if (!seen) unique.push_back(*it);
  }

  SweepSearch search;
  for (double a : unique) search.candidates.push_back({a, SumOfAltitudes_m(reachable, a), 0, 0});
  std::stable_sort(
      search.candidates.begin(), search.candidates.end(),
      [](const SweepCandidate& x, const SweepCandidate& y) { return x.altitude_m < y.altitude_m; });
  DecompositionOptions merged;
  merged.merge_below_width_m = footprint.swath_width_m();
  DecompositionOptions swept = merged;
  swept.exact = false;
  auto count = [&](SweepCandidate* c, const DecompositionOptions& how) {
    if (checkpoint) checkpoint();
    Decomposition d = DecomposeRegion(reachable, c->sweep_angle_rad, how);
    c->cell_count = static_cast<int>(d.cells.size());
    c->lane_count = static_cast<int>(LayLanes(d, admissible_centres, footprint, options).size());
    c->exact = how.exact;
    return d;
  };
  int best_estimate = -1;
  for (SweepCandidate& c : search.candidates) {
    count(&c, swept);
    if (best_estimate < 0 || c.lane_count < best_estimate) best_estimate = c.lane_count;
  }
  const double contention = kSweepContention * best_estimate + kSweepContentionLanes;
  const SweepCandidate* best = nullptr;
  for (SweepCandidate& c : search.candidates) {
    if (c.lane_count > contention) continue;
    Decomposition d = count(&c, merged);
    if (!best || c.lane_count < best->lane_count ||
        (c.lane_count == best->lane_count && c.cell_count < best->cell_count)) {  // then altitude
      best = &c;
      search.best_decomposition = std::move(d);
    }
  }
  if (best) search.best_sweep_angle_rad = best->sweep_angle_rad;
  return search;
}

}  // namespace trowel::coverage
