#include "planner/plan.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "coverage/verification.h"
#include "dynamics/steady_state.h"
#include "planner/check.h"
#include "planner/ordering.h"
#include "planner/routes.h"

namespace trowel::planner {
namespace {

using coverage::Lane;
using coverage::Link;

constexpr double kInf = std::numeric_limits<double>::infinity();

// One way of running a cell: its lanes in running order, and the links between them.
struct CellWay {
  std::vector<Lane> lanes;
  std::vector<std::optional<Link>> link_after;  // link from lane i to lane i+1, if straight
};

std::vector<CellWay> WaysOf(const std::vector<Lane>& lanes, const coverage::Region& admissible) {
  std::vector<CellWay> ways;
  for (int w = 0; w < 4; ++w) {
    CellWay way;
    way.lanes = lanes;
    if (w & 1) std::reverse(way.lanes.begin(), way.lanes.end());
    if (w & 2)
      for (Lane& l : way.lanes) std::swap(l.start, l.end);
    way.link_after.assign(way.lanes.size(), std::nullopt);
    for (const Link& link : coverage::LinkLanes(way.lanes, admissible))
      if (link.lane_before >= 0 && link.lane_before < static_cast<int>(way.lanes.size()))
        way.link_after[link.lane_before] = link;
    ways.push_back(std::move(way));
  }
  return ways;
}

// Splits a cell's lanes into strips that can be run back and forth without a detour. Where a
// column breaks the admissible slice, coverage lays several lanes at one offset; run in its order
// the machine would cross the column at every turn. A strip takes one lane per offset, each the
// lane that overlaps the strip's previous lane most along the lane direction; lanes in a strip
// alternate direction. Strips are then ordered like cells (ordering.h).
std::vector<std::vector<Lane>> SplitIntoStrips(const std::vector<Lane>& lanes,
                                               double sweep_angle_rad) {
  const double dx = std::cos(sweep_angle_rad), dy = std::sin(sweep_angle_rad);
  struct Placed {
    Lane lane;
    double offset, low, high;
  };
  std::vector<Placed> placed;
  for (const Lane& l : lanes) {
    const double a = l.start.x_m * dx + l.start.y_m * dy, b = l.end.x_m * dx + l.end.y_m * dy;
    placed.push_back({l, -l.start.x_m * dy + l.start.y_m * dx, std::min(a, b), std::max(a, b)});
  }
  std::stable_sort(placed.begin(), placed.end(), [](const Placed& p, const Placed& q) {
    return p.offset < q.offset - 1e-6 || (std::fabs(p.offset - q.offset) <= 1e-6 && p.low < q.low);
  });
  // Lane spacing: the smallest step between distinct offsets.
  double spacing = kInf;
  for (size_t i = 1; i < placed.size(); ++i) {
    const double step = placed[i].offset - placed[i - 1].offset;
    if (step > 1e-6) spacing = std::min(spacing, step);
  }
  std::vector<std::vector<Placed>> strips;
  for (const Placed& p : placed) {
    int best = -1;
    double best_overlap = 0.0;
    for (size_t s = 0; s < strips.size(); ++s) {
      const Placed& last = strips[s].back();
      if (p.offset - last.offset < 1e-6) continue;           // one lane per offset in a strip
      if (p.offset - last.offset > 1.5 * spacing) continue;  // only the next offset continues
      const double overlap = std::min(p.high, last.high) - std::max(p.low, last.low);
      const double shorter = std::min(p.high - p.low, last.high - last.low);
      if (overlap > 0.5 * shorter && overlap > best_overlap) {
        best = static_cast<int>(s);
        best_overlap = overlap;
      }
    }
    if (best < 0) {
      strips.push_back({p});
    } else {
      strips[best].push_back(p);
    }
  }
  std::vector<std::vector<Lane>> out;
  for (const auto& strip : strips) {
    std::vector<Lane> run;
    for (size_t i = 0; i < strip.size(); ++i) {
      Lane l = strip[i].lane;
      // Alternate: even lanes along +sweep direction, odd ones back.
      const bool forward = (l.end.x_m - l.start.x_m) * dx + (l.end.y_m - l.start.y_m) * dy > 0;
      if (forward != (i % 2 == 0)) std::swap(l.start, l.end);
      run.push_back(l);
    }
    out.push_back(std::move(run));
  }
  return out;
}

TourPose EntryOf(const CellWay& w) {
  const Lane& l = w.lanes.front();
  return {l.start.x_m, l.start.y_m, l.heading_rad()};
}
TourPose ExitOf(const CellWay& w) {
  const Lane& l = w.lanes.back();
  return {l.end.x_m, l.end.y_m, l.heading_rad()};
}

std::string CellName(int pass, int cell) {
  return "pass " + std::to_string(pass) + " cell " + std::to_string(cell);
}

// The admissible centre nearest to p: p itself, or a point a millimetre inside the closest
// point of the region's boundary.
coverage::Point2 NearestAdmissible(const coverage::Region& region, coverage::Point2 p) {
  if (coverage::Contains(region, p)) return p;
  coverage::Point2 best = p;
  double best_d = kInf;
  auto visit = [&](const coverage::Ring& ring) {
    const auto& q = ring.points;
    for (size_t i = 0; i < q.size(); ++i) {
      const coverage::Point2 a = q[i], b = q[(i + 1) % q.size()];
      const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m, len2 = dx * dx + dy * dy;
      const double t =
          len2 > 0 ? std::clamp(((p.x_m - a.x_m) * dx + (p.y_m - a.y_m) * dy) / len2, 0.0, 1.0)
                   : 0.0;
      const coverage::Point2 c{a.x_m + t * dx, a.y_m + t * dy};
      const double d = std::hypot(c.x_m - p.x_m, c.y_m - p.y_m);
      if (d < best_d) {
        best_d = d;
        best = c;
      }
    }
  };
  for (const auto& polygon : region) {
    visit(polygon.outer);
    for (const auto& hole : polygon.holes) visit(hole);
  }
  for (int k = 0; k < 16; ++k) {
    const double a = 2.0 * dynamics::kPi * k / 16.0;
    const coverage::Point2 inside{best.x_m + 1e-3 * std::cos(a), best.y_m + 1e-3 * std::sin(a)};
    if (coverage::Contains(region, inside)) return inside;
  }
  return best;
}

// Uncovered patches worth a trip: any above kMopUpPatch_m2, which a finisher would see; while the
// pass is short of kMopUpTargetRatio, also the small ones down to kMopUpNoise_m2 (below that a
// patch is raster noise along an edge).
constexpr double kMopUpPatch_m2 = 0.25;
constexpr double kMopUpNoise_m2 = 0.02;
constexpr double kMopUpTargetRatio = 0.997;

// "feature 2 ("ramp"): entry (0, 1) is closer than the machine's reach ..."
std::string EntryNotAdmissible(const coverage::Site& site, const coverage::Footprint& footprint) {
  const std::string where =
      coverage::DescribeFeature(site.entry_feature_index, site.entry_name, "entry");
  char message[300];
  std::snprintf(message, sizeof message,
                ": entry (%g, %g) is closer than the machine's reach (L + R2 = %g m) to the "
                "slab's edge or to an obstacle: set down there, a disc would be off the slab or "
                "over the obstacle",
                site.entry->x_m, site.entry->y_m, footprint.reach_m());
  return where + message;
}

}  // namespace

bool PlanOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (passes < 1 || passes > 32) return fail("passes must be between 1 and 32");
  if (!std::isfinite(overlap) || overlap < 0.0 || overlap >= 1.0)
    return fail("overlap must be in [0, 1)");
  if (sweep_angle_rad && !std::isfinite(*sweep_angle_rad))
    return fail("sweep angle must be finite");
  if (lane_speed_mps && (!std::isfinite(*lane_speed_mps) || !(*lane_speed_mps > 0.0)))
    return fail("lane speed must be a positive number");
  dynamics::SimulationOptions sim{step_s, sample_period_s};
  std::string why;
  if (!sim.IsValid(&why)) return fail(why);
  if (sample_period_s > 0.1 + 1e-12)
    return fail("sample_period_s must be at most 0.1 s (contracts.md)");
  return true;
}

coverage::Footprint CoverageFootprintOf(const dynamics::Machine& m) {
  coverage::Footprint f;
  f.disc_radius_m = m.ring_outer_radius_m;
  f.half_spacing_m = m.disc_half_spacing_m;
  return f;
}

Plan PlanSite(const coverage::Site& site, const dynamics::Machine& machine,
              const PlanOptions& options, const PlanProgress& progress) {
  const auto clock_start = std::chrono::steady_clock::now();
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("plan options: " + error);
  if (!dynamics::ValidateMachine(machine, &error)) throw std::invalid_argument(error);
  const double v_max = dynamics::MaxSpeed(machine);
  const double lane_speed = options.lane_speed_mps.value_or(v_max);
  if (lane_speed > v_max * (1.0 + 1e-12)) {
    std::ostringstream m;
    m << "lane speed " << lane_speed << " m/s exceeds the machine's v_max = " << v_max << " m/s";
    throw std::invalid_argument(m.str());
  }
  // Progress at each stage; `poll` re-asks at most every 20 ms from inner loops, so that a
  // cancellation (a deadline, a client gone) stops the planner promptly.
  double last_fraction = 0.0;
  std::string last_stage;
  auto last_call = std::chrono::steady_clock::now();
  auto report = [&](double fraction, const std::string& stage) {
    last_fraction = fraction;
    last_stage = stage;
    last_call = std::chrono::steady_clock::now();
    if (progress && !progress(fraction, stage)) throw PlanCancelled();
  };
  auto poll = [&]() {
    if (progress && std::chrono::steady_clock::now() - last_call > std::chrono::milliseconds(20))
      report(last_fraction, last_stage);
  };

  Plan plan;
  plan.site_name = site.name;
  plan.machine = machine;
  plan.options = options;
  plan.lane_speed_mps = lane_speed;

  report(0.0, "coverage");
  const coverage::Footprint footprint = CoverageFootprintOf(machine);
  coverage::CoverageOptions co;
  co.passes = options.passes;
  co.overlap = options.overlap;
  co.cross_passes = options.cross_passes;
  co.sweep_angle_rad = options.sweep_angle_rad;
  // The planner drives its own turns (quarter turns and links) and mops up what they leave, so
  // coverage's perimeter runs and lane-swath estimate are not used: the trajectory is verified.
  co.perimeter_runs = false;
  co.verify_lanes = false;
  co.checkpoint = poll;
  plan.coverage = coverage::PlanCoverage(site, footprint, co);
  const coverage::Region& admissible = plan.coverage.region.admissible_centres;

  // The machine is set down at the entry, so it must fit there: a centre outside the admissible
  // region puts a disc off the slab or over an obstacle before the plan has begun (found by
  // tests/fuzz/pipeline_fuzz with an entry on the slab's edge).
  if (site.entry && !coverage::Contains(admissible, {site.entry->x_m, site.entry->y_m}))
    throw std::invalid_argument(EntryNotAdmissible(site, footprint));

  report(0.15, "routes");
  RouteOptions ro;
  ro.speed_mps = v_max;
  ro.yaw_rate_radps = dynamics::MaxYawRate(machine);
  ro.margin_m = 0.0;
  const RoutePlanner router(admissible, ro);
  RouteTimes times(router);
  auto hop = [&](const TourPose& a, const TourPose& b) {
    poll();
    return times.Time({a.x_m, a.y_m, a.heading_rad}, {b.x_m, b.y_m, b.heading_rad}, true);
  };
  // No route is faster than the straight one, obstacles or not: no polyline is shorter, and none
  // turns less (its legs' bearings must include, or surround by more than a half turn, the
  // bearing from a to b, so its headings sweep at least from a's heading round to that bearing
  // and on to b's). In the open it is the route itself.
  auto hop_bound = [&](const TourPose& a, const TourPose& b) {
    return StopTurnGoTime({{a.x_m, a.y_m}, {b.x_m, b.y_m}}, a.heading_rad, b.heading_rad, true,
                          ro);
  };

  // Start: the entry pose, or the first lane of the first pass.
  dynamics::State start;
  if (site.entry) {
    start.x_m = site.entry->x_m;
    start.y_m = site.entry->y_m;
    start.heading_rad = site.entry->heading_rad;
  } else {
    for (const auto& p : plan.coverage.passes)
      if (!p.lanes.empty()) {
        start.x_m = p.lanes.front().start.x_m;
        start.y_m = p.lanes.front().start.y_m;
        start.heading_rad = p.lanes.front().heading_rad();
        break;
      }
  }
  plan.start = start;
  Executor ex(machine, start, options.step_s);
  // The executor keeps the samples of what it lays: the mop-up verifies them, and they are the
  // plan's trajectory.
  ex.RecordSamples(options.sample_period_s);

  auto follow = [&](const Route& route, SegmentRole role, int pass, double speed) {
    for (size_t i = 1; i < route.waypoints.size(); ++i)
      ex.MoveTo({route.waypoints[i].x_m, route.waypoints[i].y_m}, speed, role, pass);
  };

  const int pass_count = static_cast<int>(plan.coverage.passes.size());
  for (int k = 0; k < pass_count; ++k) {
    const coverage::PassPlan& pass = plan.coverage.passes[k];
    report(0.2 + 0.6 * k / pass_count,
           "pass " + std::to_string(k + 1) + " of " + std::to_string(pass_count));
    // Group lanes by cell, keeping coverage's order inside a cell.
    std::vector<std::vector<Lane>> by_cell(pass.decomposition.cells.size());
    for (const Lane& l : pass.lanes)
      if (l.cell >= 0 && l.cell < static_cast<int>(by_cell.size())) by_cell[l.cell].push_back(l);

    std::vector<int> cell_ids;
    std::vector<std::vector<CellWay>> ways;
    std::vector<CellWays> tour_ways;
    const TourPose here{ex.state().x_m, ex.state().y_m, ex.state().heading_rad};
    for (int c = 0; c < static_cast<int>(by_cell.size()); ++c)
      for (const std::vector<Lane>& strip : SplitIntoStrips(by_cell[c], pass.sweep_angle_rad)) {
        auto cell_ways = WaysOf(strip, admissible);
        const coverage::Pose2 from{here.x_m, here.y_m, here.heading_rad};
        const coverage::Pose2 to{cell_ways[0].lanes.front().start.x_m,
                                 cell_ways[0].lanes.front().start.y_m, 0.0};
        // The cheap query first; the full one only to say why a cell cannot be reached.
        const Route probe =
            times.Time(from, to, false) == kInf ? router.Plan(from, to, false) : Route{};
        if (!probe.message.empty() && !probe.found) {
          plan.issues.push_back(
              {k, c,
               CellName(k, c) +
                   " cannot be reached from the machine's position: " + probe.message});
          continue;
        }
        CellWays tw;
        for (const CellWay& w : cell_ways) {
          tw.entry.push_back(EntryOf(w));
          tw.exit.push_back(ExitOf(w));
        }
        cell_ids.push_back(c);
        ways.push_back(std::move(cell_ways));
        tour_ways.push_back(std::move(tw));
      }
    std::optional<TourPose> finish;
    if (k + 1 == pass_count && site.exit)
      finish = TourPose{site.exit->x_m, site.exit->y_m, site.exit_heading_rad.value_or(0.0)};
    const Tour tour = OrderCells(here, finish, tour_ways, hop, hop_bound);
    const size_t pass_first_segment = ex.segments().size();
    const dynamics::State pass_start = ex.state();

    for (size_t i = 0; i < tour.order.size(); ++i) {
      report(0.2 + 0.6 * (k + 0.9 * i / tour.order.size()) / pass_count,
             "pass " + std::to_string(k + 1) + " of " + std::to_string(pass_count));
      const CellWay& way = ways[tour.order[i]][tour.way[i]];
      const int cell = cell_ids[tour.order[i]];
      const Lane& first = way.lanes.front();
      const Route in = router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                                   {first.start.x_m, first.start.y_m, first.heading_rad()}, true);
      if (!in.found) {
        plan.issues.push_back(
            {k, cell, CellName(k, cell) + ": no route to its first lane: " + in.message});
        continue;
      }
      follow(in, SegmentRole::kTransit, k, v_max);
      for (size_t j = 0; j < way.lanes.size(); ++j) {
        const Lane& lane = way.lanes[j];
        poll();
        ex.RotateTo(lane.heading_rad(), j == 0 ? SegmentRole::kTransit : SegmentRole::kTurn, k);
        ex.Advance(lane.length_m(), lane_speed, SegmentRole::kLane, k);
        ++plan.metrics.lane_count;
        if (j + 1 == way.lanes.size()) break;
        ++plan.metrics.turn_count;
        const Lane& next = way.lanes[j + 1];
        if (way.link_after[j]) {
          ex.MoveTo({next.start.x_m, next.start.y_m}, lane_speed, SegmentRole::kTurn, k);
        } else {
          const Route turn =
              router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                          {next.start.x_m, next.start.y_m, next.heading_rad()}, true);
          if (!turn.found) {
            plan.issues.push_back({k, cell,
                                   CellName(k, cell) + ": no way from lane " + std::to_string(j) +
                                       " to the next: " + turn.message});
            break;
          }
          follow(turn, SegmentRole::kTurn, k, lane_speed);
        }
      }
    }
    // Mop-up: lanes end with quarter turns, which finish a lane's end where it meets the slab
    // edge square on; where it meets it at a slant a little is left. Verify the pass and send the
    // machine to each patch left, for a full turn in place at the nearest admissible centre.
    // The pass's samples follow the one at its start time (where it began: pass_start).
    const double pass_start_s = pass_first_segment < ex.segments().size()
                                    ? ex.segments()[pass_first_segment].start_s
                                    : ex.time_s();
    const auto at_start =
        std::lower_bound(ex.samples().begin(), ex.samples().end(), pass_start_s,
                         [](const dynamics::Sample& s, double t) { return s.t_s < t; });
    const size_t pass_first_sample = static_cast<size_t>(at_start - ex.samples().begin()) + 1;
    for (int round = 0; round < 2; ++round) {
      poll();
      std::vector<coverage::TimedPose> poses;
      poses.reserve(ex.samples().size() - pass_first_sample + 1);
      poses.push_back({0.0, pass_start.x_m, pass_start.y_m, pass_start.heading_rad, k});
      for (size_t i = pass_first_sample; i < ex.samples().size(); ++i) {
        const dynamics::State& s = ex.samples()[i].state;
        poses.push_back({ex.samples()[i].t_s, s.x_m, s.y_m, s.heading_rad, k});
      }
      poll();
      const coverage::CoverageReport pass_cover =
          coverage::VerifyCoverage(plan.coverage.region.reachable, poses, footprint);
      poll();
      std::vector<coverage::Point2> targets;
      const double smallest =
          pass_cover.coverage_ratio < kMopUpTargetRatio ? kMopUpNoise_m2 : kMopUpPatch_m2;
      for (const coverage::PolygonWithHoles& patch : pass_cover.uncovered) {
        if (coverage::Area(patch) < smallest) continue;
        coverage::Point2 centre{0, 0};
        for (const auto& q : patch.outer.points) centre = {centre.x_m + q.x_m, centre.y_m + q.y_m};
        const double n = static_cast<double>(patch.outer.points.size());
        targets.push_back(NearestAdmissible(admissible, {centre.x_m / n, centre.y_m / n}));
      }
      if (targets.empty()) break;
      std::vector<coverage::Point2> visited;
      while (!targets.empty()) {
        // Greedy: nearest patch first; a full turn finishes everything within the reach.
        size_t best = 0;
        for (size_t t = 1; t < targets.size(); ++t)
          if (std::hypot(targets[t].x_m - ex.state().x_m, targets[t].y_m - ex.state().y_m) <
              std::hypot(targets[best].x_m - ex.state().x_m, targets[best].y_m - ex.state().y_m))
            best = t;
        poll();
        const coverage::Point2 target = targets[best];
        targets.erase(targets.begin() + static_cast<long>(best));
        bool near_visited = false;
        for (const auto& v : visited)
          near_visited |=
              std::hypot(v.x_m - target.x_m, v.y_m - target.y_m) < 0.5 * footprint.reach_m();
        if (near_visited) continue;
        const Route to = router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                                     {target.x_m, target.y_m, 0.0}, false);
        if (!to.found) continue;
        follow(to, SegmentRole::kTransit, k, v_max);
        ex.RotateBy(2.0 * dynamics::kPi, SegmentRole::kTurn, k);
        visited.push_back(target);
      }
    }
  }
  if (site.exit) {
    const Route out =
        router.Plan({ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
                    {site.exit->x_m, site.exit->y_m, site.exit_heading_rad.value_or(0.0)},
                    site.exit_heading_rad.has_value());
    if (out.found) {
      follow(out, SegmentRole::kTransit, pass_count - 1, v_max);
      if (site.exit_heading_rad)
        ex.RotateTo(*site.exit_heading_rad, SegmentRole::kTransit, pass_count - 1);
    } else {
      plan.issues.push_back({pass_count - 1, -1, "the exit cannot be reached: " + out.message});
    }
  }
  plan.segments = ex.segments();

  report(0.85, "simulation");
  plan.trajectory = ex.samples();

  // The pass of each sample: that of the segment in force over the step leading to it.
  plan.sample_pass = SamplePasses(plan.segments, plan.trajectory);

  report(0.9, "verification");
  std::vector<coverage::TimedPose> poses;
  poses.reserve(plan.trajectory.size());
  for (size_t i = 0; i < plan.trajectory.size(); ++i) {
    const auto& s = plan.trajectory[i];
    poses.push_back({s.t_s, s.state.x_m, s.state.y_m, s.state.heading_rad, plan.sample_pass[i]});
  }
  const coverage::CoverageReport covered =
      coverage::VerifyCoverage(plan.coverage.region.reachable, poses, footprint);

  PlanMetrics& m = plan.metrics;
  m.pour_area_m2 = plan.coverage.region.pour_area_m2;
  m.reachable_area_m2 = plan.coverage.region.reachable_area_m2;
  m.edge_band_area_m2 = plan.coverage.region.edge_band_area_m2;
  m.covered_area_m2 = covered.covered_area_m2;
  m.coverage_ratio = covered.coverage_ratio;
  for (int k = 0; k < pass_count; ++k) {
    PassMetrics pm{k, 0.0, 0.0};
    for (const auto& p : covered.passes)
      if (p.pass == k) pm = {k, p.covered_area_m2, p.coverage_ratio};
    m.passes.push_back(pm);
  }
  for (size_t i = 1; i < plan.trajectory.size(); ++i)
    m.path_length_m += std::hypot(plan.trajectory[i].state.x_m - plan.trajectory[i - 1].state.x_m,
                                  plan.trajectory[i].state.y_m - plan.trajectory[i - 1].state.y_m);
  m.duration_s = plan.trajectory.empty() ? 0.0 : plan.trajectory.back().t_s;
  const double spacing = coverage::LaneSpacing_m(footprint, {options.overlap});
  m.lower_bound_duration_s = pass_count * m.reachable_area_m2 / (spacing * v_max);
  m.planning_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  report(1.0, "done");
  return plan;
}

PlanRecord RecordOf(const Plan& plan) {
  return {plan.machine,  plan.options.step_s, plan.options.passes,
          plan.segments, plan.trajectory,     plan.sample_pass};
}

}  // namespace trowel::planner
