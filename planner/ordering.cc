#include "planner/ordering.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>
#include <vector>

namespace trowel::planner {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Values by slot: a dense table while it stays small (a pass of up to about 250 cells), else a
// hash map. Costs are ≥ 0 or +inf, so kUnknown marks a slot not filled yet.
class Memo {
 public:
  static constexpr double kUnknown = -1.0;
  static constexpr size_t kMaxDense = size_t{1} << 20;

  explicit Memo(size_t slots) : dense_(slots <= kMaxDense ? slots : 0, kUnknown) {}

  double& At(size_t slot) {
    if (!dense_.empty()) return dense_[slot];
    return sparse_.try_emplace(slot, kUnknown).first->second;
  }

 private:
  std::vector<double> dense_;
  std::unordered_map<size_t, double> sparse_;
};

// Memoises hop costs and their bounds in dense tables: the route planner is the expensive part,
// and the searches below ask the same few thousand pairs over and over.
class CostTable {
 public:
  static constexpr int kMaxWays = 4;

  CostTable(const coverage::Pose2& start, const std::optional<coverage::Pose2>& finish,
            const std::vector<CellWays>& cells, const HopCost& cost, const HopBound& bound)
      : start_(start),
        finish_(finish),
        cells_(cells),
        cost_(cost),
        bound_(bound),
        to_count_(cells.size() * kMaxWays),
        hops_((to_count_ + 1) * (to_count_ + 1)),
        bounds_((to_count_ + 1) * (to_count_ + 1)) {
    for (const CellWays& c : cells)
      if (c.entry.size() > static_cast<size_t>(kMaxWays) || c.exit.size() != c.entry.size())
        throw std::invalid_argument("OrderCells: a cell has more than 4 ways, or unpaired ends");
  }

  // A lower bound of Hop(...), without calling the cost (0 when there is no bound).
  double Bound(int cell, int way, int to_cell, int to_way) {
    if (!bound_) return 0.0;
    double& slot = bounds_.At(Slot(cell, way, to_cell, to_way));
    if (slot == Memo::kUnknown) slot = bound_(From(cell, way), cells_[to_cell].entry[to_way]);
    return slot;
  }

  // From the start (cell −1) or the exit of (cell, way), to the entry of (to_cell, to_way).
  double Hop(int cell, int way, int to_cell, int to_way) {
    double& slot = hops_.At(Slot(cell, way, to_cell, to_way));
    if (slot == Memo::kUnknown) slot = cost_(From(cell, way), cells_[to_cell].entry[to_way]);
    return slot;
  }
  // From the exit of (cell, way) to the finish, if any.
  double ToFinish(int cell, int way) {
    if (!finish_) return 0.0;
    double& slot = hops_.At(Slot(cell, way, -1, 0));
    if (slot == Memo::kUnknown) slot = cost_(From(cell, way), *finish_);
    return slot;
  }

 private:
  const coverage::Pose2& From(int cell, int way) const {
    return cell < 0 ? start_ : cells_[cell].exit[way];
  }
  // Rows: the start, then each (cell, way) exit; columns: each (cell, way) entry, then the finish.
  size_t Slot(int cell, int way, int to_cell, int to_way) const {
    const size_t row = cell < 0 ? 0 : 1 + static_cast<size_t>(cell) * kMaxWays + way;
    const size_t column =
        to_cell < 0 ? to_count_ : static_cast<size_t>(to_cell) * kMaxWays + to_way;
    return row * (to_count_ + 1) + column;
  }

  coverage::Pose2 start_;
  std::optional<coverage::Pose2> finish_;
  const std::vector<CellWays>& cells_;
  const HopCost& cost_;
  const HopBound& bound_;
  size_t to_count_;
  Memo hops_;
  Memo bounds_;
};

double TourCost(CostTable& t, const std::vector<int>& order, const std::vector<int>& way) {
  double total = 0.0;
  int cell = -1, w = 0;
  for (size_t i = 0; i < order.size(); ++i) {
    total += t.Hop(cell, w, order[i], way[i]);
    cell = order[i];
    w = way[i];
  }
  if (cell >= 0) total += t.ToFinish(cell, w);
  return total;
}

// Best way for each cell given the order (a shortest path through a layered graph).
void BestWays(CostTable& t, const std::vector<CellWays>& cells, const std::vector<int>& order,
              std::vector<int>* way) {
  const size_t n = order.size();
  if (n == 0) return;
  std::vector<std::vector<double>> best(n);
  std::vector<std::vector<int>> back(n);
  for (size_t i = 0; i < n; ++i) {
    const int ways = static_cast<int>(cells[order[i]].entry.size());
    best[i].assign(ways, kInf);
    back[i].assign(ways, -1);
    for (int w = 0; w < ways; ++w) {
      if (i == 0) {
        best[i][w] = t.Hop(-1, 0, order[0], w);
        continue;
      }
      for (size_t p = 0; p < best[i - 1].size(); ++p) {
        if (best[i - 1][p] + t.Bound(order[i - 1], static_cast<int>(p), order[i], w) >= best[i][w])
          continue;
        const double c = best[i - 1][p] + t.Hop(order[i - 1], static_cast<int>(p), order[i], w);
        if (c < best[i][w]) {
          best[i][w] = c;
          back[i][w] = static_cast<int>(p);
        }
      }
    }
  }
  int w_best = 0;
  double c_best = kInf;
  for (size_t w = 0; w < best[n - 1].size(); ++w) {
    const double c = best[n - 1][w] + t.ToFinish(order[n - 1], static_cast<int>(w));
    if (c < c_best) {
      c_best = c;
      w_best = static_cast<int>(w);
    }
  }
  way->assign(n, 0);
  for (size_t i = n; i-- > 0;) {
    (*way)[i] = w_best;
    w_best = back[i][w_best];
    if (w_best < 0) w_best = 0;
  }
}

// Lower bound of the best cost of an order: the layered shortest path on bounds alone.
double OrderBound(CostTable& t, const std::vector<CellWays>& cells, const std::vector<int>& order) {
  std::vector<double> best;
  for (int w = 0; w < static_cast<int>(cells[order[0]].entry.size()); ++w)
    best.push_back(t.Bound(-1, 0, order[0], w));
  for (size_t i = 1; i < order.size(); ++i) {
    std::vector<double> next(cells[order[i]].entry.size(), kInf);
    for (size_t w = 0; w < next.size(); ++w)
      for (size_t p = 0; p < best.size(); ++p)
        next[w] = std::min(next[w], best[p] + t.Bound(order[i - 1], static_cast<int>(p), order[i],
                                                      static_cast<int>(w)));
    best = next;
  }
  return *std::min_element(best.begin(), best.end());
}

Tour ExactTour(CostTable& t, const std::vector<CellWays>& cells, const std::vector<int>& ids) {
  const int n = static_cast<int>(ids.size());
  const int ways = 4;
  // best[mask][last][way]
  const size_t states = (size_t{1} << n);
  std::vector<double> best(states * n * ways, kInf);
  std::vector<int> parent(states * n * ways, -1);
  auto at = [&](size_t mask, int last, int w) { return (mask * n + last) * ways + w; };
  for (int i = 0; i < n; ++i)
    for (int w = 0; w < static_cast<int>(cells[ids[i]].entry.size()); ++w)
      best[at(size_t{1} << i, i, w)] = t.Hop(-1, 0, ids[i], w);
  for (size_t mask = 1; mask < states; ++mask) {
    for (int last = 0; last < n; ++last) {
      if (!(mask & (size_t{1} << last))) continue;
      for (int w = 0; w < static_cast<int>(cells[ids[last]].entry.size()); ++w) {
        const double here = best[at(mask, last, w)];
        if (here == kInf) continue;
        for (int next = 0; next < n; ++next) {
          if (mask & (size_t{1} << next)) continue;
          for (int v = 0; v < static_cast<int>(cells[ids[next]].entry.size()); ++v) {
            const size_t m2 = mask | (size_t{1} << next);
            if (here + t.Bound(ids[last], w, ids[next], v) >= best[at(m2, next, v)]) continue;
            const double c = here + t.Hop(ids[last], w, ids[next], v);
            if (c < best[at(m2, next, v)]) {
              best[at(m2, next, v)] = c;
              parent[at(m2, next, v)] = last * ways + w;
            }
          }
        }
      }
    }
  }
  const size_t full = states - 1;
  double c_best = kInf;
  int last_best = -1, w_best = 0;
  for (int last = 0; last < n; ++last)
    for (int w = 0; w < static_cast<int>(cells[ids[last]].entry.size()); ++w) {
      const double c = best[at(full, last, w)] + t.ToFinish(ids[last], w);
      if (c < c_best) {
        c_best = c;
        last_best = last;
        w_best = w;
      }
    }
  Tour tour;
  if (last_best < 0) return tour;
  size_t mask = full;
  int last = last_best, w = w_best;
  while (last >= 0) {
    tour.order.push_back(ids[last]);
    tour.way.push_back(w);
    const int p = parent[at(mask, last, w)];
    mask &= ~(size_t{1} << last);
    last = p < 0 ? -1 : p / ways;
    w = p < 0 ? 0 : p % ways;
  }
  std::reverse(tour.order.begin(), tour.order.end());
  std::reverse(tour.way.begin(), tour.way.end());
  tour.cost = c_best;
  return tour;
}

Tour HeuristicTour(CostTable& t, const std::vector<CellWays>& cells, std::vector<int> remaining) {
  Tour tour;
  int cell = -1, w = 0;
  // Greedy: always the cheapest next (cell, way).
  while (!remaining.empty()) {
    double c_best = kInf;
    size_t i_best = 0;
    int w_best = 0;
    // Candidates by their bound, so that the real cost is asked only while it could still win.
    std::vector<std::tuple<double, size_t, int>> candidates;
    for (size_t i = 0; i < remaining.size(); ++i)
      for (int v = 0; v < static_cast<int>(cells[remaining[i]].entry.size()); ++v)
        candidates.emplace_back(t.Bound(cell, w, remaining[i], v), i, v);
    std::sort(candidates.begin(), candidates.end());
    for (const auto& [bound, i, v] : candidates) {
      if (bound >= c_best) break;
      const double c = t.Hop(cell, w, remaining[i], v);
      if (c < c_best) {
        c_best = c;
        i_best = i;
        w_best = v;
      }
    }
    cell = remaining[i_best];
    w = w_best;
    tour.order.push_back(cell);
    tour.way.push_back(w);
    remaining.erase(remaining.begin() + static_cast<long>(i_best));
  }
  BestWays(t, cells, tour.order, &tour.way);
  tour.cost = TourCost(t, tour.order, tour.way);
  // Improve: move one cell elsewhere (Or-opt) or reverse a stretch (2-opt), re-choosing ways.
  bool improved = true;
  for (int round = 0; improved && round < 500; ++round) {
    improved = false;
    const size_t n = tour.order.size();
    for (size_t i = 0; i < n && !improved; ++i) {
      for (size_t j = i > kTourMoveWindow ? i - kTourMoveWindow : 0;
           j < std::min(n, i + kTourMoveWindow + 1) && !improved; ++j) {
        if (i == j) continue;
        std::vector<int> order = tour.order;
        if (j > i) {
          std::reverse(order.begin() + static_cast<long>(i),
                       order.begin() + static_cast<long>(j) + 1);
        } else {
          const int moved = order[i];
          order.erase(order.begin() + static_cast<long>(i));
          order.insert(order.begin() + static_cast<long>(j), moved);
        }
        if (OrderBound(t, cells, order) >= tour.cost - 1e-9) continue;
        std::vector<int> way;
        BestWays(t, cells, order, &way);
        const double c = TourCost(t, order, way);
        if (c < tour.cost - 1e-9) {
          tour = {order, way, c};
          improved = true;
        }
      }
    }
  }
  return tour;
}

}  // namespace

Tour OrderCells(const coverage::Pose2& start, const std::optional<coverage::Pose2>& finish,
                const std::vector<CellWays>& cells, const HopCost& cost, const HopBound& bound) {
  CostTable table(start, finish, cells, cost, bound);
  std::vector<int> ids;
  for (int i = 0; i < static_cast<int>(cells.size()); ++i) ids.push_back(i);
  if (ids.empty()) return {};
  Tour tour = static_cast<int>(ids.size()) <= kExactTourCells ? ExactTour(table, cells, ids)
                                                              : HeuristicTour(table, cells, ids);
  return tour;
}

}  // namespace trowel::planner
