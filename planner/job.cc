#include "planner/job.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "coverage/region.h"
#include "dynamics/steady_state.h"
#include "planner/internal/parallel.h"
#include "planner/job_check.h"
#include "planner/routes.h"
#include "planner/trajectory.h"

namespace trowel::planner {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kHalfPi = 1.57079632679489661923;
// Part plans made at once.
constexpr size_t kPlanningThreads = 4;
// A machine counts as at rest below this speed (m/s, rad/s): where an item may begin.
constexpr double kAtRest = 1e-5;
// A start that brings two machines too close is put off by this, doubling, this many times.
constexpr double kFirstDelay_s = 30.0;
constexpr int kDelayTries = 6;
// A strip's seam may move this far off the equal-area line to keep clear of obstacles.
constexpr double kSeamShift_m = 3.0;
// A route's stop-turn-go time leaves out the lags (each leg and turn starts and ends at rest):
// a machine is sent off this much earlier, and a start estimated this much later.
constexpr double kRouteLagFactor = 1.15;
constexpr double kRouteLag_s = 5.0;
double DriveTime_s(double stop_turn_go_s) { return stop_turn_go_s * kRouteLagFactor + kRouteLag_s; }
// Neighbouring strips overlap by this across their seam.
constexpr double kSeamOverlap_m = 0.06;

std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string Format(const char* format, ...) {
  char buffer[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  return buffer;
}

std::string ZoneName(const Job& job, int z) {
  return Format("zone %d (\"%s\")", z, job.zones[static_cast<size_t>(z)].name.c_str());
}

std::string MachineName(const Job& job, int m) {
  return Format("machine %d (\"%s\")", m, job.machines[static_cast<size_t>(m)].name.c_str());
}

bool Finite(double v) { return std::isfinite(v); }

// The first key (as a profile file names it) in which two profiles differ, with both values;
// empty where they are the same.
std::string FirstDifference(const dynamics::Machine& a, const dynamics::Machine& b) {
  const std::pair<const char*, std::pair<double, double>> keys[] = {
      {"mass_kg", {a.mass_kg, b.mass_kg}},
      {"yaw_inertia_kg_m2", {a.YawInertia(), b.YawInertia()}},
      {"ring_inner_radius_m", {a.ring_inner_radius_m, b.ring_inner_radius_m}},
      {"ring_outer_radius_m", {a.ring_outer_radius_m, b.ring_outer_radius_m}},
      {"disc_half_spacing_m", {a.disc_half_spacing_m, b.disc_half_spacing_m}},
      {"disc_speed_radps[0]", {a.disc_speed_radps[0], b.disc_speed_radps[0]}},
      {"disc_speed_radps[1]", {a.disc_speed_radps[1], b.disc_speed_radps[1]}},
      {"tilt_limit_rad", {a.tilt_limit_rad, b.tilt_limit_rad}},
      {"mortar.stiffness_n_per_m3", {a.mortar.stiffness_n_per_m3, b.mortar.stiffness_n_per_m3}},
      {"mortar.friction", {a.mortar.friction, b.mortar.friction}},
      {"mortar.steel_surface_energy_j_per_m2",
       {a.mortar.steel_surface_energy_j_per_m2, b.mortar.steel_surface_energy_j_per_m2}},
      {"mortar.mortar_surface_energy_j_per_m2",
       {a.mortar.mortar_surface_energy_j_per_m2, b.mortar.mortar_surface_energy_j_per_m2}},
      {"mortar.asperity_radius_m", {a.mortar.asperity_radius_m, b.mortar.asperity_radius_m}},
      {"mortar.stick_ratio", {a.mortar.stick_ratio, b.mortar.stick_ratio}}};
  for (const auto& [key, values] : keys)
    if (values.first != values.second)
      return Format("%s (%.17g against %.17g)", key, values.first, values.second);
  return "";
}

coverage::Footprint FootprintOf(const dynamics::Machine& m) { return CoverageFootprintOf(m); }

// The pour as a region.
coverage::Region PourRegion(const Job& job) { return {job.site.pour}; }

// The first pass's window opens: from then on a zone carries a machine.
double OpensAt(const Job& job, int z) {
  return job.zones[static_cast<size_t>(z)].placed_at_s + job.passes.front().earliest_s;
}

// A region cut into `count` strips of equal area by lines along lane_angle_rad: each strip's
// lanes then run along its seams, and machines sweeping their strips side by side keep a strip's
// width apart.
std::vector<coverage::PolygonWithHoles> CutIntoStrips(
    const coverage::Region& region, int count, double lane_angle_rad,
    const std::vector<coverage::Obstacle>& obstacles, double keep_off_m) {
  if (count <= 1) return region;
  // In a frame turned by −lane_angle_rad the lanes run along x and the cuts are y = const.
  const coverage::Region turned = coverage::Rotate(region, -lane_angle_rad);
  const coverage::Box2 box = coverage::Bounds(turned);
  const double total = coverage::Area(turned);
  auto between = [&](double y0, double y1) {
    coverage::PolygonWithHoles band;
    const double pad = 1.0;
    band.outer.points = {{box.min_x_m - pad, y0},
                         {box.max_x_m + pad, y0},
                         {box.max_x_m + pad, y1},
                         {box.min_x_m - pad, y1}};
    return coverage::Within(turned, {band});
  };
  // The obstacles' extents across the lanes (clearance included), in the turned frame.
  std::vector<coverage::Box2> blocked;
  for (const coverage::Obstacle& o : obstacles) {
    coverage::Box2 b =
        coverage::Bounds(coverage::Rotate(coverage::ObstacleShape(o).outer, -lane_angle_rad));
    b.min_y_m -= o.clearance_m;
    b.max_y_m += o.clearance_m;
    blocked.push_back(b);
  }
  std::vector<double> cuts = {box.min_y_m - 1.0};
  for (int i = 1; i < count; ++i) {
    double lo = box.min_y_m, hi = box.max_y_m;  // bisection for i/count of the area below
    for (int it = 0; it < 40; ++it) {
      const double c = 0.5 * (lo + hi);
      (coverage::Area(between(box.min_y_m - 1.0, c)) < total * i / count ? lo : hi) = c;
    }
    // A seam through a column leaves each strip a notch whose corners no disc reaches: the cut
    // moves off every obstacle by keep_off_m (within kSeamShift_m of the equal-area line).
    const double even = 0.5 * (lo + hi);
    double cut = even;
    for (double shift = 0.0; shift <= kSeamShift_m; shift += 0.25) {
      auto clear = [&](double y) {
        for (const coverage::Box2& b : blocked)
          if (y > b.min_y_m - keep_off_m && y < b.max_y_m + keep_off_m) return false;
        return y > cuts.back() + 2.0 * keep_off_m;
      };
      if (clear(even - shift)) {
        cut = even - shift;
        break;
      }
      if (clear(even + shift)) {
        cut = even + shift;
        break;
      }
    }
    cuts.push_back(cut);
  }
  cuts.push_back(box.max_y_m + 1.0);
  // Neighbouring strips overlap by kSeamOverlap_m, so that the seam's planned clearance, which
  // neither strip's plan would reach, is finished by both.
  std::vector<coverage::PolygonWithHoles> parts;
  for (int i = 0; i < count; ++i) {
    const double y0 = cuts[static_cast<size_t>(i)] - (i > 0 ? 0.5 * kSeamOverlap_m : 0.0);
    const double y1 =
        cuts[static_cast<size_t>(i) + 1] + (i + 1 < count ? 0.5 * kSeamOverlap_m : 0.0);
    for (const auto& piece : between(y0, y1))
      parts.push_back(coverage::Rotate(piece, lane_angle_rad));
  }
  return parts;
}

// A part of a zone as a site of its own: its piece of the pour, the obstacles near it, no entry
// (the plan sets the machine down at its first lane).
coverage::Site PartSite(const Job& job, const coverage::PolygonWithHoles& part,
                        const std::string& name) {
  coverage::Site s;
  s.name = name;
  s.pour_name = name;
  s.pour = part;
  coverage::Orient(&s.pour);
  const coverage::Box2 b = coverage::Bounds(part.outer);
  for (const coverage::Obstacle& o : job.site.obstacles) {
    const coverage::Box2 ob = coverage::Bounds(coverage::ObstacleShape(o).outer);
    const double g = o.clearance_m + 1e-6;
    if (ob.max_x_m + g < b.min_x_m || ob.min_x_m - g > b.max_x_m || ob.max_y_m + g < b.min_y_m ||
        ob.min_y_m - g > b.max_y_m)
      continue;
    s.obstacles.push_back(o);
  }
  return s;
}

// Where a strip's plan sets the machine down: on its admissible centres at the corner first along
// the strip's normal (then along its lanes), facing along the lanes, so that the strips of a
// zone are swept side by side in one direction. Nothing where the machine fits nowhere.
std::optional<coverage::Pose2> StripEntry(const coverage::Site& strip, const dynamics::Machine& m,
                                          double clearance_m, double lane_angle_rad) {
  const coverage::Reachability r =
      coverage::ReachableRegion(strip, CoverageFootprintOf(m), clearance_m);
  const coverage::Region turned = coverage::Rotate(r.admissible_centres, -lane_angle_rad);
  std::optional<coverage::Point2> best;
  double cx = 0.0, cy = 0.0;
  size_t n = 0;
  for (const auto& piece : turned)
    for (const coverage::Point2& p : piece.outer.points) {
      cx += p.x_m, cy += p.y_m, ++n;
      if (!best || p.y_m < best->y_m - 1e-6 || (p.y_m < best->y_m + 1e-6 && p.x_m < best->x_m))
        best = p;
    }
  if (!best || n == 0) return std::nullopt;
  cx /= static_cast<double>(n), cy /= static_cast<double>(n);
  // A little inside, towards the middle of the centres.
  for (const double step : {0.02, 0.05, 0.2, 0.5}) {
    const double dx = cx - best->x_m, dy = cy - best->y_m, d = std::hypot(dx, dy);
    if (d <= step) break;
    const coverage::Point2 q{best->x_m + step * dx / d, best->y_m + step * dy / d};
    if (!coverage::Contains(turned, q)) continue;
    const coverage::Point2 back = coverage::Rotate(q, lane_angle_rad);
    return coverage::Pose2{back.x_m, back.y_m, lane_angle_rad};
  }
  return std::nullopt;
}

// One pass over one part of a zone: the part plan's commands of that pass, from rest to rest.
struct Item {
  int zone = 0, part = 0, part_count = 1, pass = 0;
  std::vector<PlanSegment> segments;  // on the part plan's clock
  dynamics::State start;              // at rest, where its first segment begins
  double duration_s = 0.0;
  double coverage_ratio = 0.0;  // the part plan's own figure for the pass
  std::string fault;            // why it cannot be driven (the part plan fell short), or empty
  double window_start_s = 0.0, window_end_s = 0.0;
};

// The state sampled at time t (a sample lies at every segment boundary).
dynamics::State StateAt(const std::vector<dynamics::Sample>& samples, double t) {
  auto it = std::lower_bound(samples.begin(), samples.end(), t - 1e-9,
                             [](const dynamics::Sample& s, double v) { return s.t_s < v; });
  if (it == samples.end()) return samples.back().state;
  return it->state;
}

bool AtRest(const dynamics::State& s) {
  return std::fabs(s.u_mps) < kAtRest && std::fabs(s.w_mps) < kAtRest &&
         std::fabs(s.omega_radps) < kAtRest;
}

// A one-pass plan of a part as the item of job pass `pass`; leading transits are left to the
// machine's own route.
Item ItemOf(const Plan& plan, int zone, int part, int part_count, int pass) {
  Item item;
  item.zone = zone;
  item.part = part;
  item.part_count = part_count;
  item.pass = pass;
  std::vector<PlanSegment> segs = plan.segments;
  if (!plan.metrics.passes.empty()) item.coverage_ratio = plan.metrics.passes[0].coverage_ratio;
  // The item begins at rest, where another machine can take it up: at the first segment
  // boundary where the machine stands still, and past the transits leading to the first lane,
  // which the machine's own route replaces.
  auto at_rest_before = [&](size_t i) { return AtRest(StateAt(plan.trajectory, segs[i].start_s)); };
  size_t first = 0;
  while (first < segs.size() && !at_rest_before(first)) ++first;
  for (size_t i = first; i < segs.size() && segs[i].role == SegmentRole::kTransit; ++i)
    if (i + 1 < segs.size() && at_rest_before(i + 1)) first = i + 1;
  segs.erase(segs.begin(), segs.begin() + static_cast<long>(first));
  for (const PlanSegment& s : segs)
    if (s.role == SegmentRole::kLift)
      item.fault = "the part is in pieces the machine cannot drive between";
  if (segs.empty()) {
    item.fault = "the part plan has no command for this pass";
  } else {
    item.start = StateAt(plan.trajectory, segs.front().start_s);
    item.start.u_mps = item.start.w_mps = item.start.omega_radps = 0.0;
    item.duration_s = segs.back().start_s + segs.back().duration_s - segs.front().start_s;
  }
  if (item.fault.empty() && item.coverage_ratio < plan.options.min_coverage)
    item.fault = Format("the part plan covers %.2f %% of the part in this pass",
                        100.0 * item.coverage_ratio);
  item.segments = std::move(segs);
  return item;
}

// Transit routes over the zones open at a time, one router per set of open zones (for the job's
// one profile: ValidateJob holds every machine to machine 0's).
class OpenRouters {
 public:
  explicit OpenRouters(const Job& job) : job_(job) {}

  // The router over the zones open at time t, and the admissible centres it routes on.
  const RoutePlanner& At(double t) { return *Open(t).router; }
  const coverage::Region& AdmissibleAt(double t) { return Open(t).admissible; }

 private:
  struct Routes {
    coverage::Region admissible;
    std::unique_ptr<RoutePlanner> router;
  };

  const Routes& Open(double t) {
    std::string key;
    for (size_t z = 0; z < job_.zones.size(); ++z)
      key += OpensAt(job_, static_cast<int>(z)) <= t + 1e-9 ? '1' : '0';
    if (auto found = routes_.find(key); found != routes_.end()) return *found->second;
    coverage::Region closed;
    for (size_t z = 0; z < job_.zones.size(); ++z)
      if (key[z] == '0') closed.push_back(job_.zones[z].polygon);
    const coverage::Region region = coverage::Without(PourRegion(job_), closed);
    const dynamics::Machine& machine = job_.machines.front().machine;
    coverage::Region admissible;
    for (const coverage::PolygonWithHoles& piece : region) {
      if (coverage::Area(piece) < 1e-6) continue;
      const coverage::Reachability r = coverage::ReachableRegion(
          PartSite(job_, piece, "open"), FootprintOf(machine), job_.options.clearance_m);
      admissible.insert(admissible.end(), r.admissible_centres.begin(), r.admissible_centres.end());
    }
    // Legs keep the router's margin off the centres' boundary (the lags carry a machine a few
    // millimetres off a leg); ends on it are allowed.
    auto router = std::make_unique<RoutePlanner>(admissible, RouteOptions::ForMachine(machine));
    auto routes = std::make_unique<Routes>(Routes{std::move(admissible), std::move(router)});
    return *(routes_[key] = std::move(routes));
  }

  const Job& job_;
  std::map<std::string, std::unique_ptr<Routes>> routes_;
};

// A machine's part of the schedule as it is laid.
struct MachineRun {
  std::optional<Executor> ex;  // set once the machine is set down
  double free_s = 0.0;         // when it has done what it was given
  dynamics::State at;          // where it stands then
  double enclosing_m = 0.0;    // L + R2
};

// Where machine `run` is at time t: its sample there (linear between samples), its last pose
// after its last sample; nullopt before it is set down.
std::optional<coverage::Point2> PositionAt(const MachineRun& run, double t) {
  if (!run.ex) return std::nullopt;
  const auto& s = run.ex->samples();
  if (s.empty() || t < s.front().t_s - 1e-9) return std::nullopt;
  if (t >= s.back().t_s) return coverage::Point2{s.back().state.x_m, s.back().state.y_m};
  auto it = std::lower_bound(s.begin(), s.end(), t,
                             [](const dynamics::Sample& a, double v) { return a.t_s < v; });
  if (it == s.begin()) return coverage::Point2{it->state.x_m, it->state.y_m};
  const auto& b = *it;
  const auto& a = *(it - 1);
  const double f = b.t_s > a.t_s ? (t - a.t_s) / (b.t_s - a.t_s) : 1.0;
  return coverage::Point2{a.state.x_m + f * (b.state.x_m - a.state.x_m),
                          a.state.y_m + f * (b.state.y_m - a.state.y_m)};
}

// The items of every zone cut into a number of parts, by that number: they depend on the zones,
// the profile and the options only, so a job scheduled for more machines plans each cut once.
struct PartCache {
  std::map<int, std::vector<Item>> items;  // by parts per zone
  // The lane direction of each zone's passes in its plan uncut (zone by zone, pass by pass): the
  // direction its strips are cut along.
  std::vector<std::vector<double>> lane_angles;
};

class Scheduler {
 public:
  Scheduler(const Job& job, int parts_per_zone, PartCache* cache, const JobProgress& progress,
            double progress_lo, double progress_hi)
      : job_(job),
        parts_(parts_per_zone),
        cache_(cache),
        progress_(progress),
        lo_(progress_lo),
        hi_(progress_hi),
        routers_(job) {}

  Schedule Run() {
    PlanParts();
    Assign();
    return Assemble();
  }

 private:
  void Report(double f, const std::string& stage) {
    if (progress_ && !progress_(lo_ + (hi_ - lo_) * f, stage)) throw PlanCancelled();
  }

  // Each zone's piece of the pour planned whole with the job's passes (one part), or, cut into
  // strips along each pass's lanes, each strip planned for that pass alone: the items.
  void PlanParts() {
    if (auto found = cache_->items.find(parts_); found != cache_->items.end()) {
      items_ = found->second;
      return;
    }
    const int passes = static_cast<int>(job_.passes.size());
    const dynamics::Machine& machine = job_.machines.front().machine;
    const bool whole = parts_ == 1;
    if (!whole && cache_->lane_angles.empty()) {
      // The strips are cut along the lanes of the whole zone's plan.
      const int asked = parts_;
      parts_ = 1;
      PlanParts();
      parts_ = asked;
      items_.clear();
    }
    // One plan to make: a part for one pass.
    struct Task {
      coverage::Site site;
      PlanOptions options;
      int zone = 0, part = 0, part_count = 1, pass = 0;
      Item item;
      double angle_rad = 0.0;  // the plan's lane direction
    };
    std::vector<Task> tasks;
    if (whole) {
      // Pass by pass, each planned from rest where the machine is set down on it (a pass of a
      // plan of several begins where the last ended, often still settling, which another machine
      // cannot take up): pass 0 in its best direction, each later one at 90° to the one before
      // (cross passes) or along it.
      cache_->lane_angles.assign(job_.zones.size(), std::vector<double>(passes, 0.0));
      for (size_t z = 0; z < job_.zones.size(); ++z) {
        const coverage::Region piece = ZoneOnPour(job_, static_cast<int>(z));
        for (size_t j = 0; j < piece.size(); ++j) {
          Task t;
          t.site = PartSite(job_, piece[j], job_.zones[z].name);
          t.options = job_.options;
          t.options.passes = 1;
          t.zone = static_cast<int>(z);
          t.part = static_cast<int>(j);
          t.part_count = static_cast<int>(piece.size());
          tasks.push_back(std::move(t));
        }
      }
      Report(0.0, "planning the zones' first pass");
      RunAll(&tasks, 0.3);
      const size_t firsts = tasks.size();
      for (size_t i = 0; i < firsts; ++i) {
        if (tasks[i].part == 0)
          cache_->lane_angles[static_cast<size_t>(tasks[i].zone)][0] = tasks[i].angle_rad;
        for (int k = 1; k < passes; ++k) {
          Task t = tasks[i];
          t.item = Item{};
          t.pass = k;
          t.options.sweep_angle_rad = coverage::WrapAngle(
              tasks[i].angle_rad + (job_.options.cross_passes ? k * kHalfPi : 0.0));
          tasks.push_back(std::move(t));
        }
      }
      std::vector<Task> later(std::make_move_iterator(tasks.begin() + static_cast<long>(firsts)),
                              std::make_move_iterator(tasks.end()));
      tasks.resize(firsts);
      Report(0.3, "planning the zones' later passes");
      RunAll(&later, 0.6);
      for (Task& t : later) {
        if (t.part == 0)
          cache_->lane_angles[static_cast<size_t>(t.zone)][static_cast<size_t>(t.pass)] =
              t.angle_rad;
        tasks.push_back(std::move(t));
      }
    } else {
      // Strips cut along each pass's lanes. A seam keeps a machine's width (its reach each side,
      // with the clearance) off every obstacle, so the strips on both sides finish the slab
      // between them.
      const double keep_off = 2.0 * (machine.disc_half_spacing_m + machine.ring_outer_radius_m +
                                     job_.options.clearance_m) +
                              kSeamOverlap_m;
      for (size_t z = 0; z < job_.zones.size(); ++z) {
        const coverage::Region piece = ZoneOnPour(job_, static_cast<int>(z));
        for (int k = 0; k < passes; ++k) {
          const double angle = cache_->lane_angles[z][static_cast<size_t>(k)];
          const auto strips = CutIntoStrips(piece, parts_, angle, job_.site.obstacles, keep_off);
          for (size_t j = 0; j < strips.size(); ++j) {
            Task t;
            t.site = PartSite(job_, strips[j],
                              job_.zones[z].name + " pass " + std::to_string(k) + " strip " +
                                  std::to_string(j + 1) + "/" + std::to_string(strips.size()));
            t.site.entry = StripEntry(t.site, machine, job_.options.clearance_m, angle);
            t.options = job_.options;
            t.options.passes = 1;
            t.options.sweep_angle_rad = angle;
            t.zone = static_cast<int>(z);
            t.part = static_cast<int>(j);
            t.part_count = static_cast<int>(strips.size());
            t.pass = k;
            tasks.push_back(std::move(t));
          }
        }
      }
      Report(0.0, "planning the zones' strips");
      RunAll(&tasks, 0.6);
    }
    // In a fixed order (zone, pass, part), whatever order the plans were made in.
    std::stable_sort(tasks.begin(), tasks.end(), [](const Task& a, const Task& b) {
      return std::tie(a.zone, a.pass, a.part) < std::tie(b.zone, b.pass, b.part);
    });
    for (Task& t : tasks) {
      const JobZone& zone = job_.zones[static_cast<size_t>(t.item.zone)];
      const JobPass& pass = job_.passes[static_cast<size_t>(t.item.pass)];
      t.item.window_start_s = zone.placed_at_s + pass.earliest_s;
      t.item.window_end_s = zone.placed_at_s + pass.latest_s;
      items_.push_back(std::move(t.item));
    }
    cache_->items[parts_] = items_;
  }

  // Makes every task's plan, on as many threads as the machine has cores (at most
  // kPlanningThreads): plans are independent of each other, and each is deterministic.
  template <typename Tasks>
  void RunAll(Tasks* tasks, double to) {
    internal::ForEachOnCores(tasks->size(), kPlanningThreads, [&](size_t i) {
      auto& t = (*tasks)[i];
      t.item = PlanItem(t.site, t.options, t.zone, t.part, t.part_count, t.pass, &t.angle_rad);
    });
    Report(to, "planned " + std::to_string(tasks->size()) + " part passes");
  }

  // The item of one part's one-pass plan, or its fault where the part cannot be planned; the
  // plan's lane direction in *angle_rad.
  Item PlanItem(const coverage::Site& site, const PlanOptions& o, int zone, int part,
                int part_count, int pass, double* angle_rad) {
    try {
      const Plan plan = PlanSite(site, job_.machines.front().machine, o);
      if (!plan.coverage.passes.empty()) *angle_rad = plan.coverage.passes[0].sweep_angle_rad;
      return ItemOf(plan, zone, part, part_count, pass);
    } catch (const std::invalid_argument& e) {
      Item item;
      item.zone = zone;
      item.part = part;
      item.part_count = part_count;
      item.pass = pass;
      item.fault = e.what();
      return item;
    }
  }

  // When every item of the zone's previous pass is done; -inf for pass 0, +inf while one is not
  // assigned yet.
  double PreviousPassDone(const Item& item) const {
    if (item.pass == 0) return -kInf;
    double done = -kInf;
    for (size_t i = 0; i < items_.size(); ++i) {
      const Item& o = items_[i];
      if (o.zone != item.zone || o.pass != item.pass - 1) continue;
      if (!assigned_[i]) return kInf;
      done = std::max(done, end_[i]);
    }
    return done;
  }

  // The estimate of an item on a machine: when it would start and end (the stop-turn-go route
  // time there, without the lags, which the laying finds).
  struct Estimate {
    double start_s = kInf, end_s = kInf;
    double route_s = kInf;  // the drive there: of machines that would end together, the nearer
    // Whether `this` is the better machine for the item than `other`: it ends sooner, or as
    // soon (to a second) but has less far to drive (the one standing at the zone).
    bool Before(const Estimate& other) const {
      if (std::fabs(end_s - other.end_s) > 1.0) return end_s < other.end_s;
      return route_s < other.route_s;
    }
  };
  Estimate EstimateOn(const Item& item, int m) {
    const MachineRun& run = runs_[static_cast<size_t>(m)];
    const JobMachine& jm = job_.machines[static_cast<size_t>(m)];
    const double ready = std::max(item.window_start_s, PreviousPassDone(item));
    if (ready == kInf) return {};
    const coverage::Pose2 from =
        run.ex ? coverage::Pose2{run.at.x_m, run.at.y_m, run.at.heading_rad} : jm.entry;
    double depart = std::max(run.ex ? run.free_s : jm.available_from_s, OpensAt(job_, item.zone));
    if (!run.ex) depart = std::max(depart, OpensUnder(jm));
    const double route_s = routers_.At(depart).Time(
        from, {item.start.x_m, item.start.y_m, item.start.heading_rad}, true);
    if (!std::isfinite(route_s)) return {};
    Estimate e;
    e.start_s = std::max(ready, depart + DriveTime_s(route_s));
    e.end_s = e.start_s + item.duration_s;
    e.route_s = route_s;
    return e;
  }

  // When the machine may be set down at its entry: once every zone under its discs there (any
  // zone within L + R2 of the entry) carries it.
  double OpensUnder(const JobMachine& jm) const {
    const double reach = jm.machine.disc_half_spacing_m + jm.machine.ring_outer_radius_m;
    const coverage::Point2 p{jm.entry.x_m, jm.entry.y_m};
    double opens = -kInf;
    for (size_t z = 0; z < job_.zones.size(); ++z) {
      const coverage::PolygonWithHoles& zone = job_.zones[z].polygon;
      bool under = coverage::Contains(zone, p);
      auto near = [&](const coverage::Ring& ring) {
        for (size_t i = 0; i < ring.points.size() && !under; ++i)
          under = coverage::DistanceToSegment(p, ring.points[i],
                                              ring.points[(i + 1) % ring.points.size()]) < reach;
      };
      near(zone.outer);
      for (const coverage::Ring& h : zone.holes) near(h);
      if (under) opens = std::max(opens, OpensAt(job_, static_cast<int>(z)));
    }
    return opens;
  }

  void Assign() {
    runs_.resize(job_.machines.size());
    for (size_t m = 0; m < job_.machines.size(); ++m) {
      const auto& mm = job_.machines[m].machine;
      runs_[m].enclosing_m = mm.disc_half_spacing_m + mm.ring_outer_radius_m;
      runs_[m].free_s = job_.machines[m].available_from_s;
    }
    assigned_.assign(items_.size(), false);
    end_.assign(items_.size(), kInf);
    start_.assign(items_.size(), kInf);
    machine_of_.assign(items_.size(), -1);
    size_t done = 0;
    for (size_t i = 0; i < items_.size(); ++i)
      if (!items_[i].fault.empty()) {
        assigned_[i] = true;  // never driven: the issue says why
        end_[i] = -kInf;
        ++done;
      }
    while (done < items_.size()) {
      Report(0.6 + 0.35 * static_cast<double>(done) / static_cast<double>(items_.size()),
             "scheduling");
      // Every open candidate's best machine.
      struct Candidate {
        size_t item;
        int machine;
        Estimate e;
      };
      std::vector<Candidate> candidates;
      double earliest_end = kInf;
      for (size_t i = 0; i < items_.size(); ++i) {
        if (assigned_[i]) continue;
        if (PreviousPassDone(items_[i]) == kInf) continue;  // its previous pass is not done
        Candidate best{i, -1, {}};
        for (size_t m = 0; m < runs_.size(); ++m) {
          const Estimate e = EstimateOn(items_[i], static_cast<int>(m));
          if (std::isfinite(e.end_s) && (best.machine < 0 || e.Before(best.e)))
            best = {i, static_cast<int>(m), e};
        }
        if (best.machine < 0) continue;
        candidates.push_back(best);
        earliest_end = std::min(earliest_end, best.e.end_s);
      }
      if (candidates.empty()) {
        // What is left cannot be reached (no route to it on the open zones).
        for (size_t i = 0; i < items_.size(); ++i)
          if (!assigned_[i]) {
            items_[i].fault = "no machine can drive there over zones that carry it";
            assigned_[i] = true;
            end_[i] = -kInf;
            ++done;
          }
        break;
      }
      // Of those that could start before the earliest could end, the one whose window closes
      // first.
      const Candidate* pick = nullptr;
      for (const Candidate& c : candidates) {
        if (c.e.start_s >= earliest_end) continue;
        if (!pick || items_[c.item].window_end_s < items_[pick->item].window_end_s - 1e-9)
          pick = &c;
      }
      if (!pick) pick = &candidates.front();
      // On its best machine, or, where that cannot keep the machines apart, on the next best
      // that can; failing all, on the best, the check to say where they come too close.
      std::vector<std::pair<Estimate, int>> order;
      for (size_t m = 0; m < runs_.size(); ++m) {
        const Estimate e = EstimateOn(items_[pick->item], static_cast<int>(m));
        if (std::isfinite(e.end_s)) order.push_back({e, static_cast<int>(m)});
      }
      std::stable_sort(order.begin(), order.end(),
                       [](const auto& a, const auto& b) { return a.first.Before(b.first); });
      bool laid = false;
      for (const auto& [e, m] : order)
        if ((laid = Lay(pick->item, m, e.start_s, false))) break;
      if (!laid) Lay(pick->item, pick->machine, pick->e.start_s, true);
      ++done;
    }
  }

  // Whether machine m's samples from index `from` on keep the separation from every other
  // machine, and every other machine's samples after m's last keep it from where m then stands;
  // the first time they do not, and the other machine, in *when and *who.
  bool Separated(int m, size_t from, double* when, int* who) const {
    const MachineRun& run = runs_[static_cast<size_t>(m)];
    const auto& s = run.ex->samples();
    for (size_t o = 0; o < runs_.size(); ++o) {
      if (static_cast<int>(o) == m || !runs_[o].ex) continue;
      const double need = job_.separation_m + run.enclosing_m + runs_[o].enclosing_m;
      for (size_t i = from; i < s.size(); ++i) {
        const auto p = PositionAt(runs_[o], s[i].t_s);
        if (!p) continue;
        if (std::hypot(s[i].state.x_m - p->x_m, s[i].state.y_m - p->y_m) < need) {
          *when = s[i].t_s;
          *who = static_cast<int>(o);
          return false;
        }
      }
      const auto& other = runs_[o].ex->samples();
      const dynamics::State& last = s.back().state;
      for (auto it = std::upper_bound(other.begin(), other.end(), s.back().t_s,
                                      [](double v, const dynamics::Sample&q) { return v < q.t_s; });
           it != other.end(); ++it)
        if (std::hypot(it->state.x_m - last.x_m, it->state.y_m - last.y_m) < need) {
          *when = it->t_s;
          *who = static_cast<int>(o);
          return false;
        }
    }
    return true;
  }

  // Machine o, standing where its plan ends, drives out of the way of machine m's samples from
  // index `from` on: to the place on the zones open then farthest from them (of a few tried),
  // leaving when its plan ends. Kept only if then every machine keeps the separation; returns the
  // mark to undo it by, or nothing (nothing laid).
  std::optional<Executor::Mark> MoveAside(int o, int m, size_t from) {
    MachineRun& run = runs_[static_cast<size_t>(o)];
    Executor& ex = *run.ex;
    const auto& theirs = runs_[static_cast<size_t>(m)].ex->samples();
    std::vector<coverage::Point2> path;
    for (size_t i = from; i < theirs.size(); i += 10)
      path.push_back({theirs[i].state.x_m, theirs[i].state.y_m});
    if (path.empty()) return std::nullopt;
    const double depart = ex.time_s();
    const coverage::Region& admissible = routers_.AdmissibleAt(depart);
    // Places on a 2 m grid over the open centres, by their least distance to m's path.
    const coverage::Box2 box = coverage::Bounds(admissible);
    std::vector<std::pair<double, coverage::Point2>> places;
    for (double x = box.min_x_m + 1.0; x < box.max_x_m; x += 2.0)
      for (double y = box.min_y_m + 1.0; y < box.max_y_m; y += 2.0) {
        if (!coverage::Contains(admissible, {x, y})) continue;
        double least = kInf;
        for (const coverage::Point2& p : path)
          least = std::min(least, std::hypot(p.x_m - x, p.y_m - y));
        places.push_back({least, {x, y}});
      }
    std::sort(places.begin(), places.end(),
              [](const auto& a, const auto& b) { return a.first > b.first; });
    const double need =
        job_.separation_m + run.enclosing_m + runs_[static_cast<size_t>(m)].enclosing_m;
    for (size_t c = 0; c < places.size() && c < 4; ++c) {
      if (places[c].first < need) break;
      const Executor::Mark mark = ex.mark();
      const coverage::Point2 to = places[c].second;
      const Route route = routers_.At(depart).Plan(
          {ex.state().x_m, ex.state().y_m, ex.state().heading_rad}, {to.x_m, to.y_m, 0.0}, false);
      if (!route.found) continue;
      const int pass = ex.segments().empty() ? 0 : ex.segments().back().pass;
      bool ok = true;
      for (size_t i = 1; i < route.waypoints.size() && ok; ++i)
        ok = static_cast<bool>(ex.MoveTo(route.waypoints[i], dynamics::MaxSpeed(ex.machine()),
                                         SegmentRole::kTransit, pass));
      double when = 0.0;
      int who = -1;
      if (ok && Separated(o, mark.samples - 1, &when, &who)) {
        run.free_s = ex.time_s();
        run.at = ex.state();
        return mark;
      }
      ex.Rollback(mark);
    }
    return std::nullopt;
  }

  // Undoes MoveAside: the machine stands where its plan ended again.
  void UndoAside(int o, const Executor::Mark& mark) {
    MachineRun& run = runs_[static_cast<size_t>(o)];
    run.ex->Rollback(mark);
    run.free_s = run.ex->time_s();
    run.at = run.ex->state();
  }

  // Drives a route on the executor (stop-turn-go, at v_max), then turns to the goal heading.
  bool Drive(Executor& ex, const Route& route, const dynamics::State& goal, int pass,
             const coverage::Region& admissible) {
    if (!job_.options.rotation_in_place)
      ex.ForbidTurnsInPlace([&admissible](const dynamics::State& q) {
        return coverage::Contains(admissible, {q.x_m, q.y_m});
      });
    const double v = dynamics::MaxSpeed(ex.machine());
    for (size_t i = 1; i < route.waypoints.size(); ++i)
      if (!ex.MoveTo(route.waypoints[i], v, SegmentRole::kTransit, pass)) return false;
    return static_cast<bool>(ex.RotateTo(goal.heading_rad, SegmentRole::kTransit, pass));
  }

  // Lays item i on machine m to start at about `start_s`: set down, wait, drive, play. Puts the
  // start off where the machines would come too close.
  // Returns whether it was laid; with `regardless`, it is laid even where no start keeps the
  // machines apart (the job check then says where they come too close).
  bool Lay(size_t i, int m, double start_s, bool regardless) {
    Item& item = items_[i];
    MachineRun& run = runs_[static_cast<size_t>(m)];
    const JobMachine& jm = job_.machines[static_cast<size_t>(m)];
    const dynamics::State goal = item.start;
    const coverage::Pose2 to{goal.x_m, goal.y_m, goal.heading_rad};
    double delay = 0.0;
    for (int attempt = 0; attempt <= kDelayTries; ++attempt) {
      const bool fresh = !run.ex;
      const double planned_start = start_s + delay;
      const coverage::Pose2 from = fresh ? jm.entry
                                         : coverage::Pose2{run.ex->state().x_m, run.ex->state().y_m,
                                                           run.ex->state().heading_rad};
      // The earliest it may leave; the route is found on the zones open then, or, failing that,
      // on those open at the planned start.
      double depart = std::max(fresh ? jm.available_from_s : run.free_s, OpensAt(job_, item.zone));
      if (fresh) depart = std::max(depart, OpensUnder(jm));
      Route route = routers_.At(depart).Plan(from, to, true);
      if (!route.found && planned_start > depart) {
        depart = planned_start;
        route = routers_.At(depart).Plan(from, to, true);
      }
      if (!route.found) {
        delay = delay == 0.0 ? kFirstDelay_s : 2.0 * delay;
        continue;
      }
      // Leave so as to arrive about when it may start.
      depart = std::max(depart, planned_start - DriveTime_s(route.time_s));
      std::optional<Executor::Mark> mark;
      if (fresh) {
        dynamics::State entry;
        entry.x_m = jm.entry.x_m;
        entry.y_m = jm.entry.y_m;
        entry.heading_rad = jm.entry.heading_rad;
        run.ex.emplace(jm.machine, entry, job_.options.step_s, depart);
        run.ex->RecordSamples(job_.options.sample_period_s);
      } else {
        mark = run.ex->mark();
        if (depart > run.ex->time_s() + 1e-6)
          (void)run.ex->Wait(depart - run.ex->time_s(), item.pass);
      }
      Executor& ex = *run.ex;
      const size_t first_sample = fresh ? 0 : mark->samples - 1;
      bool ok = Drive(ex, route, goal, item.pass, routers_.AdmissibleAt(depart));
      if (ok && planned_start > ex.time_s() + 1e-6)
        (void)ex.Wait(planned_start - ex.time_s(), item.pass);
      const double begins = ex.time_s();
      for (const PlanSegment& seg : item.segments) {
        if (!ok) break;
        PlanSegment played = seg;
        played.pass = item.pass;
        ok = static_cast<bool>(ex.Play(played));
      }
      double when = 0.0;
      int who = -1;
      bool apart = ok && Separated(m, first_sample, &when, &who);
      // In the way of one that stands where its plan ends: it moves aside, if that keeps
      // everyone apart.
      std::vector<std::pair<int, Executor::Mark>> moved;
      for (int tries = 0; ok && !apart && tries < 3; ++tries) {
        if (!(when >= runs_[static_cast<size_t>(who)].ex->time_s())) break;
        const auto aside = MoveAside(who, m, first_sample);
        if (!aside) break;
        moved.push_back({who, *aside});
        apart = Separated(m, first_sample, &when, &who);
      }
      if (ok && !apart)
        for (auto it = moved.rbegin(); it != moved.rend(); ++it) UndoAside(it->first, it->second);
      if (ok && (apart || (regardless && attempt == kDelayTries))) {
        assigned_[i] = true;
        machine_of_[i] = m;
        start_[i] = begins;
        end_[i] = ex.time_s();
        run.free_s = ex.time_s();
        run.at = ex.state();
        return true;
      }
      // Not kept: back to where it stood, and try a later start.
      if (fresh)
        run.ex.reset();
      else
        run.ex->Rollback(*mark);
      delay = delay == 0.0 ? kFirstDelay_s : 2.0 * delay;
    }
    if (!regardless) return false;
    item.fault = "no route there over the zones that carry the machine";
    assigned_[i] = true;
    end_[i] = -kInf;
    return true;
  }

  Schedule Assemble() {
    Report(0.95, "assembling");
    Schedule out;
    out.job_name = job_.name;
    out.metrics.parts_per_zone = parts_;
    double least_slack = kInf;
    // Each (zone, pass): its latest end against its window, and the faults of its parts.
    std::map<std::pair<int, int>, double> late;
    for (size_t i = 0; i < items_.size(); ++i) {
      const Item& item = items_[i];
      if (!item.fault.empty()) {
        out.issues.push_back({item.zone, item.pass,
                              Format("%s, pass %d (\"%s\"), part %d of %d: not driven: %s",
                                     ZoneName(job_, item.zone).c_str(), item.pass,
                                     job_.passes[static_cast<size_t>(item.pass)].name.c_str(),
                                     item.part + 1, item.part_count, item.fault.c_str()),
                              0.0});
        continue;
      }
      JobAssignment a;
      a.zone = item.zone;
      a.pass = item.pass;
      a.part = item.part;
      a.part_count = item.part_count;
      a.machine = machine_of_[i];
      a.start_s = start_[i];
      a.end_s = end_[i];
      a.window_start_s = item.window_start_s;
      a.window_end_s = item.window_end_s;
      a.planned_coverage_ratio = item.coverage_ratio;
      out.assignments.push_back(a);
      least_slack = std::min(least_slack, a.window_end_s - a.end_s);
      if (a.end_s > a.window_end_s + 1e-6) {
        auto& l = late[{a.zone, a.pass}];
        l = std::max(l, a.end_s - a.window_end_s);
      }
    }
    for (const auto& [key, shortfall] : late)
      out.issues.push_back(
          {key.first, key.second,
           Format("%s, pass %d (\"%s\"): ends %.0f s after its window closes",
                  ZoneName(job_, key.first).c_str(), key.second,
                  job_.passes[static_cast<size_t>(key.second)].name.c_str(), shortfall),
           shortfall});
    std::sort(out.assignments.begin(), out.assignments.end(),
              [](const JobAssignment& a, const JobAssignment& b) {
                return std::tie(a.start_s, a.machine) < std::tie(b.start_s, b.machine);
              });
    out.metrics.least_window_slack_s = std::isfinite(least_slack) ? least_slack : 0.0;
    for (size_t m = 0; m < runs_.size(); ++m) {
      MachineSchedule ms;
      ms.name = job_.machines[m].name;
      if (runs_[m].ex) {
        const Executor& ex = *runs_[m].ex;
        ms.plan.segments = ex.segments();
        ms.plan.trajectory = ex.samples();
        ms.plan.start = ex.samples().front().state;
        for (const PlanSegment& s : ms.plan.segments)
          if (s.role == SegmentRole::kWait) ms.idle_s += s.duration_s;
        out.metrics.makespan_s = std::max(out.metrics.makespan_s, ex.time_s());
      }
      out.machines.push_back(std::move(ms));
    }
    return out;
  }

  const Job& job_;
  int parts_;
  PartCache* cache_;
  JobProgress progress_;
  double lo_, hi_;
  OpenRouters routers_;
  std::vector<Item> items_;
  std::vector<MachineRun> runs_;
  std::vector<bool> assigned_;
  std::vector<double> start_, end_;
  std::vector<int> machine_of_;
};

// The machine plans' headers: what a plan file says of how it was made.
void PrepareMachinePlans(const Job& job, Schedule* schedule) {
  for (size_t m = 0; m < schedule->machines.size(); ++m) {
    Plan& plan = schedule->machines[m].plan;
    plan.site_name = job.site.name;
    plan.machine = job.machines[m].machine;
    plan.options = job.options;
    plan.options.passes = static_cast<int>(job.passes.size());
    plan.lane_speed_mps = job.options.lane_speed_mps.value_or(dynamics::MaxSpeed(plan.machine));
    if (!plan.trajectory.empty()) plan.sample_pass = SamplePasses(plan.segments, plan.trajectory);
  }
}

// The machine plans' figures and status, from the check's report of each (as PlanSite takes its
// own figures from CheckPlan).
void FinishMachinePlans(const JobCheckReport& check, Schedule* schedule) {
  for (size_t m = 0; m < schedule->machines.size(); ++m) {
    Plan& plan = schedule->machines[m].plan;
    if (plan.trajectory.empty()) {
      plan.status = PlanStatus::kComplete;
      plan.status_message = "not needed: given no work";
      continue;
    }
    const CheckReport& r = check.machine_reports[m];
    PlanMetrics& pm = plan.metrics;
    pm.duration_s = r.commands_end_s - plan.segments.front().start_s;
    pm.path_length_m = r.path_length_m;
    pm.reachable_area_m2 = r.reachable_area_m2;
    pm.covered_area_m2 = r.covered_area_m2;
    pm.coverage_ratio = r.coverage_ratio;
    pm.passes.clear();
    for (size_t k = 0; k < r.passes.size(); ++k)
      pm.passes.push_back(
          {static_cast<int>(k), r.passes[k].covered_area_m2, r.passes[k].coverage_ratio, 0.0, 0.0});
    pm.lift_count = r.lifts;
    for (const PlanSegment& s : plan.segments) {
      if (s.role == SegmentRole::kLane) ++pm.lane_count;
      if (s.role == SegmentRole::kTurn) ++pm.turn_count;
    }
    if (r.ok()) {
      plan.status = PlanStatus::kComplete;
      plan.status_message = "the check passes (coverage is judged zone by zone by the job check)";
    } else {
      plan.status = PlanStatus::kIncomplete;
      plan.status_message = "the check fails: " + r.problems.front();
      plan.issues.push_back({-1, -1, plan.status_message});
    }
  }
}

int MissedCount(const Schedule& s) { return static_cast<int>(s.issues.size()); }

bool Better(const Schedule& a, const Schedule& b) {
  if (MissedCount(a) != MissedCount(b)) return MissedCount(a) < MissedCount(b);
  return a.metrics.makespan_s < b.metrics.makespan_s - 1e-6;
}

// The machines' plans finished and the schedule judged by the independent check, whose every
// problem becomes an issue: a schedule is never complete unless CheckSchedule passes it.
void Judge(const Job& job, Schedule* schedule) {
  PrepareMachinePlans(job, schedule);
  std::vector<PlanRecord> records;
  for (const MachineSchedule& m : schedule->machines) records.push_back(RecordOf(m.plan));
  JobCheckOptions jo;
  jo.min_coverage_ratio = job.options.min_coverage;
  const JobCheckReport check = CheckSchedule(job, records, jo);
  FinishMachinePlans(check, schedule);
  for (const ZonePassCoverage& c : check.coverage)
    for (JobAssignment& a : schedule->assignments)
      if (a.zone == c.zone && a.pass == c.pass) {
        a.checked_coverage_ratio = c.coverage_ratio;
        a.checked_slab_coverage_ratio = c.slab_coverage_ratio;
      }
  schedule->metrics.least_separation_m = check.least_separation_m;
  for (const std::string& problem : check.problems)
    schedule->issues.push_back({-1, -1, "the job check: " + problem, 0.0});
  // A (zone, pass) late or not driven is an issue of that zone and pass; one short of its
  // coverage inside its window, the check's.
  schedule->windows_missed = !check.coverage_ok;
  for (const JobIssue& i : schedule->issues) schedule->windows_missed |= i.zone >= 0;
}

Schedule ScheduleOnce(const Job& job, PartCache* cache, const JobProgress& progress, double lo,
                      double hi) {
  const int machines = static_cast<int>(job.machines.size());
  std::vector<int> cuts = {1};
  if (machines > 1) cuts.push_back(machines);
  std::optional<Schedule> best;
  for (size_t c = 0; c < cuts.size(); ++c) {
    const double a = lo + (hi - lo) * static_cast<double>(c) / cuts.size();
    const double b = lo + (hi - lo) * static_cast<double>(c + 1) / cuts.size();
    Schedule s = Scheduler(job, cuts[c], cache, progress, a, b).Run();
    Judge(job, &s);
    if (!best || Better(s, *best)) best = std::move(s);
  }
  return *best;
}

}  // namespace

coverage::Region ZoneOnPour(const Job& job, int zone) {
  return coverage::Within({job.zones[static_cast<size_t>(zone)].polygon}, PourRegion(job));
}

bool ValidateJob(const Job& job, std::string* error) {
  auto fail = [&](const std::string& message) {
    *error = message;
    return false;
  };
  std::string why;
  if (!coverage::ValidateSite(job.site, &why)) return fail("site: " + why);
  if (job.zones.empty()) return fail("zones: a job needs at least one zone");
  if (job.passes.empty()) return fail("passes: a job needs at least one pass");
  if (job.passes.size() > 32) return fail("passes: at most 32");
  if (job.machines.empty()) return fail("machines: a job needs at least one machine");
  if (!Finite(job.separation_m) || job.separation_m < 0.0)
    return fail(
        Format("separation_m must be a distance of at least 0 m, got %g", job.separation_m));
  PlanOptions o = job.options;
  o.passes = static_cast<int>(job.passes.size());
  if (!o.IsValid(&why)) return fail("options: " + why);
  for (size_t k = 0; k < job.passes.size(); ++k) {
    const JobPass& p = job.passes[k];
    const std::string name = Format("pass %zu (\"%s\")", k, p.name.c_str());
    if (!Finite(p.earliest_s) || !Finite(p.latest_s))
      return fail(name + ": earliest_s and latest_s must be finite");
    if (!(p.latest_s > p.earliest_s))
      return fail(name +
                  Format(": latest_s (%g) is not after earliest_s (%g)", p.latest_s, p.earliest_s));
    if (k > 0 && p.earliest_s < job.passes[k - 1].earliest_s)
      return fail(name + ": its window opens before the previous pass's");
  }
  // Zones: simple rings (as a site's pour), then a partition of the pour.
  const double pour_area = coverage::Area(job.site.pour);
  for (size_t z = 0; z < job.zones.size(); ++z) {
    const JobZone& zone = job.zones[z];
    const std::string name = ZoneName(job, static_cast<int>(z));
    if (zone.name.empty()) return fail(name + ": a zone needs a name");
    for (size_t o2 = 0; o2 < z; ++o2)
      if (job.zones[o2].name == zone.name)
        return fail(name + ": the name is that of zone " + std::to_string(o2) + " too");
    if (!Finite(zone.placed_at_s)) return fail(name + ": placed_at_s must be finite");
    coverage::Site as_site;
    as_site.pour = zone.polygon;
    if (!coverage::ValidateSite(as_site, &why)) {
      // The check words its faults as a slab's ("pour: ring 0 ..."): here it is the zone's.
      if (why.rfind("pour: ", 0) == 0) why = why.substr(6);
      return fail(name + ": polygon: " + why);
    }
    const double outside = coverage::Area(coverage::Without({zone.polygon}, PourRegion(job)));
    if (outside > kZoneCoverTolerance * pour_area)
      return fail(name + Format(": %.3g m2 of it lies off the pour", outside));
    for (size_t o2 = 0; o2 < z; ++o2) {
      const double shared =
          coverage::Area(coverage::Within({zone.polygon}, {job.zones[o2].polygon}));
      if (shared > kZoneOverlapTolerance_m2)
        return fail(name + Format(": overlaps %s by %.3g m2",
                                  ZoneName(job, static_cast<int>(o2)).c_str(), shared));
    }
  }
  coverage::Region all;
  for (const JobZone& zone : job.zones) all.push_back(zone.polygon);
  const double left_out = coverage::Area(coverage::Without(PourRegion(job), all));
  if (left_out > kZoneCoverTolerance * pour_area)
    return fail(Format("zones: %.3g m2 of the pour (%.2f %%) is in no zone", left_out,
                       100.0 * left_out / pour_area));
  // Machines: names, profiles of one disc geometry, entries where the machine fits.
  const dynamics::Machine& first = job.machines.front().machine;
  const coverage::Reachability reach =
      coverage::ReachableRegion(job.site, FootprintOf(first), job.options.clearance_m);
  for (size_t m = 0; m < job.machines.size(); ++m) {
    const JobMachine& jm = job.machines[m];
    const std::string name = MachineName(job, static_cast<int>(m));
    if (jm.name.empty()) return fail(name + ": a machine needs a name");
    for (size_t o2 = 0; o2 < m; ++o2)
      if (job.machines[o2].name == jm.name)
        return fail(name + ": the name is that of machine " + std::to_string(o2) + " too");
    if (!dynamics::ValidateMachine(jm.machine, &why)) return fail(name + ": profile: " + why);
    if (const std::string key = FirstDifference(jm.machine, first); !key.empty())
      return fail(name + ": its profile differs from machine 0's in " + key +
                  "; the machines of a job share one profile (the zones' parts are planned "
                  "once, for that profile)");
    if (!Finite(jm.available_from_s) || jm.available_from_s < 0.0)
      return fail(name + ": available_from_s must be a time of at least 0 s");
    if (!Finite(jm.entry.x_m) || !Finite(jm.entry.y_m) || !Finite(jm.entry.heading_rad))
      return fail(name + ": entry must be finite");
    if (std::fabs(jm.entry.heading_rad) > 2.0 * dynamics::kPi)
      return fail(name + Format(": entry heading_rad %g is not within a full turn (2 pi); "
                                "headings are in radians, not degrees",
                                jm.entry.heading_rad));
    if (!coverage::Contains(job.site.pour, {jm.entry.x_m, jm.entry.y_m}))
      return fail(name + Format(": entry (%g, %g) is off the slab", jm.entry.x_m, jm.entry.y_m));
    if (!coverage::Contains(reach.admissible_centres, {jm.entry.x_m, jm.entry.y_m}))
      return fail(name + Format(": entry (%g, %g) is closer than the machine's reach (L + R2 = "
                                "%g m, with the clearance) to the slab's edge or an obstacle",
                                jm.entry.x_m, jm.entry.y_m,
                                first.disc_half_spacing_m + first.ring_outer_radius_m));
  }
  return true;
}

Schedule ScheduleJob(const Job& job, const JobProgress& progress) {
  const auto clock_start = std::chrono::steady_clock::now();
  std::string error;
  if (!ValidateJob(job, &error)) throw std::invalid_argument(error);
  PartCache cache;
  Schedule schedule = ScheduleOnce(job, &cache, progress, 0.0, 0.8);
  if (schedule.issues.empty()) {
    schedule.status = ScheduleStatus::kComplete;
    schedule.status_message =
        Format("every pass of every zone is scheduled inside its window; makespan %.0f s",
               schedule.metrics.makespan_s);
  } else {
    schedule.status = ScheduleStatus::kIncomplete;
    schedule.status_message = Format("%zu (zone, pass) issue(s); first: %s", schedule.issues.size(),
                                     schedule.issues.front().message.c_str());
    // Where windows are missed, how many machines would meet them: the first machine repeated
    // at its entry and from its time, one more at a time (the parts are planned again: the cut
    // depends on the count).
    const int given = static_cast<int>(job.machines.size());
    for (int n = given + 1; schedule.windows_missed && n <= kMaxMachinesTried; ++n) {
      Job more = job;
      for (int extra = given; extra < n; ++extra) {
        JobMachine jm = job.machines.front();
        jm.name = job.machines.front().name + "+" + std::to_string(extra - given + 1);
        more.machines.push_back(jm);
      }
      // The added machines are set down where the first is, once it has moved off.
      const double f0 = 0.8 + 0.2 * (n - given - 1) / (kMaxMachinesTried - given);
      const double f1 = 0.8 + 0.2 * (n - given) / (kMaxMachinesTried - given);
      const Schedule trial = ScheduleOnce(more, &cache, progress, f0, f1);
      if (trial.issues.empty()) {
        schedule.machines_needed = n;
        break;
      }
    }
  }
  schedule.metrics.planning_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  if (progress && !progress(1.0, "done")) throw PlanCancelled();
  return schedule;
}

}  // namespace trowel::planner
