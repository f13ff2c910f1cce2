#include "planner/job_check.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <optional>

#include "dynamics/steady_state.h"
#include "planner/internal/check_geometry.h"
#include "planner/internal/parallel.h"

namespace trowel::planner {
namespace {

namespace geo = check_geometry;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kGreenTolerance_m = 0.001;
constexpr double kSeparationTolerance_m = 0.001;

std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string Format(const char* format, ...) {
  char buffer[600];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  return buffer;
}

std::string Zone(const Job& job, size_t z) {
  return Format("zone %zu (\"%s\")", z, job.zones[z].name.c_str());
}

std::string Machine(const Job& job, size_t m) {
  return Format("machine %zu (\"%s\")", m, job.machines[m].name.c_str());
}

std::vector<std::vector<geo::Point2>> RingsOf(const coverage::PolygonWithHoles& p) {
  std::vector<std::vector<geo::Point2>> rings = {p.outer.points};
  for (const coverage::Ring& h : p.holes) rings.push_back(h.points);
  return rings;
}

// The role of the segment in force over the step that ends at each sample (the check's own
// reading: the segment whose span holds the step's end, the first sample the first segment's).
std::vector<const PlanSegment*> SegmentOfEachSample(const PlanRecord& plan) {
  std::vector<const PlanSegment*> out(plan.trajectory.size(), nullptr);
  size_t j = 0;
  for (size_t i = 0; i < plan.trajectory.size() && !plan.segments.empty(); ++i) {
    const double t = plan.trajectory[i].t_s;
    while (j + 1 < plan.segments.size() &&
           t > plan.segments[j].start_s + plan.segments[j].duration_s + 1e-9)
      ++j;
    out[i] = &plan.segments[j];
  }
  return out;
}

// Where a plan puts the machine's centre at time t: nowhere before its first sample, linear
// between samples, its last pose after.
std::optional<geo::Point2> CentreAt(const PlanRecord& plan, double t) {
  const auto& s = plan.trajectory;
  if (s.empty() || t < s.front().t_s - 1e-9) return std::nullopt;
  if (t >= s.back().t_s) return geo::Point2{s.back().state.x_m, s.back().state.y_m};
  size_t lo = 0, hi = s.size() - 1;  // s[lo].t <= t < s[hi].t
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    (s[mid].t_s <= t ? lo : hi) = mid;
  }
  const double span = s[hi].t_s - s[lo].t_s;
  const double f = span > 0.0 ? (t - s[lo].t_s) / span : 0.0;
  return geo::Point2{s[lo].state.x_m + f * (s[hi].state.x_m - s[lo].state.x_m),
                     s[lo].state.y_m + f * (s[hi].state.y_m - s[lo].state.y_m)};
}

// Whether a disc of radius r whose centre moves straight from a to b reaches more than the
// tolerance into the polygon.
bool DiscOver(geo::Point2 a, geo::Point2 b, double r,
              const std::vector<std::vector<geo::Point2>>& rings) {
  auto inside = [&](geo::Point2 p) {
    int crossings = 0;
    for (const auto& ring : rings) crossings += geo::RingContains(ring, p) ? 1 : 0;
    return crossings % 2 == 1;
  };
  if (inside(a) || inside(b)) return true;
  for (const auto& ring : rings)
    for (size_t i = 0; i < ring.size(); ++i)
      if (geo::SegmentSegmentDistance(a, b, ring[i], ring[(i + 1) % ring.size()]) <
          r - kGreenTolerance_m)
        return true;
  return false;
}

// The rows of the coverage check: the site's, 2 mm apart, and its reachable rows.
struct Rows {
  geo::RowGrid grid;
  std::vector<geo::Intervals> reachable;
  double reach_m = 0.0;
};

Rows RowsOf(const Job& job, const JobCheckOptions& options) {
  Rows r;
  double min_y = kInf, max_y = -kInf;
  for (const geo::Point2& p : job.site.pour.outer.points)
    min_y = std::min(min_y, p.y_m), max_y = std::max(max_y, p.y_m);
  r.grid = geo::GridOver(min_y, max_y, options.coverage_row_spacing_m, options.coverage_max_rows);
  const dynamics::Machine& machine = job.machines.front().machine;
  r.reach_m = machine.disc_half_spacing_m + machine.ring_outer_radius_m;
  r.reachable = geo::ReachableRows(geo::SiteOutline(job.site), r.grid, r.reach_m,
                                   std::max(0.0, job.options.clearance_m));
  return r;
}

// At most this many checks run at once.
constexpr size_t kCheckThreads = 4;

// Each machine's plan by CheckPlan on the whole site, coverage aside, the plans at once.
void JudgeMachines(const Job& job, const std::vector<PlanRecord>& plans, JobCheckReport* out) {
  JobCheckReport& r = *out;
  r.machine_reports.resize(plans.size());
  internal::ForEachOnCores(plans.size(), kCheckThreads, [&](size_t m) {
    if (plans[m].trajectory.empty()) return;
    CheckOptions co;
    co.min_coverage_ratio = 0.0;
    r.machine_reports[m] = CheckPlan(job.site, plans[m], co);
  });
  for (size_t m = 0; m < plans.size(); ++m) {
    const bool given_work = !plans[m].trajectory.empty();
    const CheckReport& c = r.machine_reports[m];
    const bool ok = !given_work || c.ok();
    r.machine_ok.push_back(ok);
    r.machine_problems.push_back(ok ? "" : c.problems.front());
    if (!ok)
      r.problems.push_back(Machine(job, m) + ": its plan fails the check: " + c.problems.front());
  }
  if (plans.size() != job.machines.size())
    r.problems.push_back(Format("the schedule has %zu machine plans for the job's %zu machines",
                                plans.size(), job.machines.size()));
}

// Zone z's coverage pass by pass, and a problem for each pass short of the threshold.
void MeasureZone(const Job& job, size_t z, const std::vector<PlanRecord>& plans,
                 const std::vector<std::vector<const PlanSegment*>>& segment_of,
                 const Rows& site_rows, const JobCheckOptions& options,
                 std::vector<ZonePassCoverage>* out, std::vector<std::string>* problems) {
  const int passes = static_cast<int>(job.passes.size());
  const geo::RowGrid& grid = site_rows.grid;
  const std::vector<geo::Intervals>& reachable = site_rows.reachable;
  const double reach = site_rows.reach_m;
  // The site's rows over the zone's extent only.
  const coverage::Box2 zb = coverage::Bounds(job.zones[z].polygon.outer);
  const int i0 = std::clamp(static_cast<int>(std::floor((zb.min_y_m - grid.y0_m) / grid.h_m)) - 1,
                            0, grid.count);
  const int i1 = std::clamp(static_cast<int>(std::ceil((zb.max_y_m - grid.y0_m) / grid.h_m)) + 1,
                            i0, grid.count);
  const geo::RowGrid rows{grid.y0_m + i0 * grid.h_m, grid.h_m, i1 - i0};
  const double near_m = reach + 0.5;
  const std::vector<geo::Intervals> zone_rows =
      geo::PolygonRows(RingsOf(job.zones[z].polygon), rows);
  // The zone as a slab of its own (its rings and the pour's blockouts, the site's
  // obstacles): what a machine reaches without a disc over another zone. Clipped to the zone
  // and to the slab's reachable rows.
  coverage::Site zone_site;
  zone_site.pour = job.zones[z].polygon;
  for (const coverage::Ring& hole : job.site.pour.holes) zone_site.pour.holes.push_back(hole);
  zone_site.obstacles = job.site.obstacles;
  const std::vector<geo::Intervals> own = geo::ReachableRows(
      geo::SiteOutline(zone_site), rows, reach, std::max(0.0, job.options.clearance_m));
  std::vector<geo::Intervals> zone_reachable(static_cast<size_t>(rows.count)),
      slab_in_zone(static_cast<size_t>(rows.count));
  for (int i = 0; i < rows.count; ++i) {
    const size_t j = static_cast<size_t>(i);
    slab_in_zone[j] = geo::Intersection(reachable[static_cast<size_t>(i0 + i)], zone_rows[j]);
    zone_reachable[j] = geo::Intersection(slab_in_zone[j], own[j]);
  }
  for (int k = 0; k < passes; ++k) {
    const double open = job.zones[z].placed_at_s + job.passes[static_cast<size_t>(k)].earliest_s;
    const double close = job.zones[z].placed_at_s + job.passes[static_cast<size_t>(k)].latest_s;
    std::vector<geo::Capsule> capsules;
    for (size_t m = 0; m < plans.size(); ++m) {
      std::vector<geo::SweptPose> poses;
      bool gap = true;
      for (size_t i = 0; i < plans[m].trajectory.size(); ++i) {
        const dynamics::Sample& s = plans[m].trajectory[i];
        const PlanSegment* seg = segment_of[m][i];
        // The step to this sample is swept where it is driven (not a wait or a lift) in pass k,
        // inside the window.
        const bool driven = seg && i > 0 && seg->pass == k && seg->role != SegmentRole::kWait &&
                            seg->role != SegmentRole::kLift &&
                            plans[m].trajectory[i - 1].t_s >= open - 1e-9 && s.t_s <= close + 1e-9;
        // Only steps whose discs can reach the zone matter to it.
        const auto near = [&](const dynamics::Sample& q) {
          return q.state.x_m > zb.min_x_m - near_m && q.state.x_m < zb.max_x_m + near_m &&
                 q.state.y_m > zb.min_y_m - near_m && q.state.y_m < zb.max_y_m + near_m;
        };
        if (driven && !near(s) && !near(plans[m].trajectory[i - 1])) {
          gap = true;
          continue;
        }
        if (!driven) {
          gap = true;
          continue;
        }
        if (gap) {
          const dynamics::Sample& p = plans[m].trajectory[i - 1];
          poses.push_back({p.t_s, p.state.x_m, p.state.y_m, p.state.heading_rad, k, true});
        }
        poses.push_back({s.t_s, s.state.x_m, s.state.y_m, s.state.heading_rad, k, false});
        gap = false;
      }
      geo::SweepOfLoggedPoses(plans[m].machine, poses, 0.001, &capsules);
    }
    const geo::CoverageFigures f = geo::MeasureCoverage(zone_reachable, rows, capsules, passes);
    const geo::CoverageFigures slab = geo::MeasureCoverage(slab_in_zone, rows, capsules, passes);
    ZonePassCoverage c;
    c.slab_reachable_area_m2 = slab.reachable_area_m2;
    c.slab_coverage_ratio = slab.passes[static_cast<size_t>(k)].coverage_ratio;
    c.zone = static_cast<int>(z);
    c.pass = k;
    c.reachable_area_m2 = f.reachable_area_m2;
    c.covered_area_m2 = f.passes[static_cast<size_t>(k)].covered_area_m2;
    c.coverage_ratio = f.passes[static_cast<size_t>(k)].coverage_ratio;
    out->push_back(c);
    if (c.coverage_ratio < options.min_coverage_ratio) {
      std::string gap;
      const auto& gaps = f.passes[static_cast<size_t>(k)].widest_gaps;
      for (size_t g = 0; g < gaps.size() && g < 3; ++g)
        gap += Format("%s y = %.3f m, x %.3f to %.3f m", g == 0 ? "; widest gaps at" : ";",
                      gaps[g].y_m, gaps[g].x0_m, gaps[g].x1_m);
      problems->push_back(Format(
          "%s, pass %d (\"%s\"): covered %.2f %% inside its window [%.0f, %.0f] s, below "
          "%.2f %%%s",
          Zone(job, z).c_str(), k, job.passes[static_cast<size_t>(k)].name.c_str(),
          100.0 * c.coverage_ratio, open, close, 100.0 * options.min_coverage_ratio, gap.c_str()));
    }
  }
}

// Coverage, zone by zone (the zones at once) and pass by pass, on the site's rows.
void JudgeCoverage(const Job& job, const std::vector<PlanRecord>& plans,
                   const std::vector<std::vector<const PlanSegment*>>& segment_of,
                   const JobCheckOptions& options, JobCheckReport* out) {
  JobCheckReport& r = *out;
  const Rows rows = RowsOf(job, options);
  std::vector<std::vector<ZonePassCoverage>> per_zone(job.zones.size());
  std::vector<std::vector<std::string>> per_zone_problem(job.zones.size());
  internal::ForEachOnCores(job.zones.size(), kCheckThreads, [&](size_t z) {
    MeasureZone(job, z, plans, segment_of, rows, options, &per_zone[z], &per_zone_problem[z]);
  });
  // Every (zone, pass) short of the threshold is a problem of its own.
  r.coverage_ok = true;
  for (size_t z = 0; z < job.zones.size(); ++z) {
    for (const ZonePassCoverage& c : per_zone[z]) {
      r.coverage.push_back(c);
      if (c.coverage_ratio < options.min_coverage_ratio) r.coverage_ok = false;
    }
    for (const std::string& problem : per_zone_problem[z]) r.problems.push_back(problem);
  }
}

void JudgeGreen(const Job& job, const std::vector<PlanRecord>& plans,
                const std::vector<std::vector<const PlanSegment*>>& segment_of,
                JobCheckReport* out) {
  JobCheckReport& r = *out;
  // Green concrete: no disc over a zone before its first window opens.
  r.green_ok = true;
  for (size_t m = 0; m < plans.size() && r.green_ok; ++m) {
    const PlanRecord& p = plans[m];
    const double r2 = p.machine.ring_outer_radius_m;
    for (size_t z = 0; z < job.zones.size() && r.green_ok; ++z) {
      const double opens = job.zones[z].placed_at_s + job.passes.front().earliest_s;
      const auto rings = RingsOf(job.zones[z].polygon);
      for (size_t i = 0; i < p.trajectory.size(); ++i) {
        const dynamics::Sample& s = p.trajectory[i];
        const double from_t = i > 0 ? p.trajectory[i - 1].t_s : s.t_s;
        if (from_t >= opens) break;
        const dynamics::Sample& a = i > 0 ? p.trajectory[i - 1] : s;
        const auto da =
            dynamics::DiscCentresAt(p.machine, a.state.x_m, a.state.y_m, a.state.heading_rad);
        const auto db =
            dynamics::DiscCentresAt(p.machine, s.state.x_m, s.state.y_m, s.state.heading_rad);
        const bool lifted =
            i > 0 && segment_of[m][i] && segment_of[m][i]->role == SegmentRole::kLift;
        if (lifted) continue;
        if (DiscOver({da.left_x_m, da.left_y_m}, {db.left_x_m, db.left_y_m}, r2, rings) ||
            DiscOver({da.right_x_m, da.right_y_m}, {db.right_x_m, db.right_y_m}, r2, rings)) {
          r.green_ok = false;
          r.first_green_violation =
              Format("%s has a disc over %s at t = %.1f s, before it opens at %.0f s",
                     Machine(job, m).c_str(), Zone(job, z).c_str(), s.t_s, opens);
          break;
        }
      }
    }
  }
  if (!r.green_ok) r.problems.push_back(r.first_green_violation);
}

void JudgeSeparation(const Job& job, const std::vector<PlanRecord>& plans, JobCheckReport* out) {
  JobCheckReport& r = *out;
  // Separation at every sample; the problem names the closest approach.
  r.separation_ok = true;
  double least = kInf;
  for (size_t a = 0; a < plans.size(); ++a) {
    const double ra = plans[a].machine.disc_half_spacing_m + plans[a].machine.ring_outer_radius_m;
    for (size_t b = 0; b < plans.size(); ++b) {
      if (a == b) continue;
      const double rb = plans[b].machine.disc_half_spacing_m + plans[b].machine.ring_outer_radius_m;
      for (const dynamics::Sample& s : plans[a].trajectory) {
        const auto q = CentreAt(plans[b], s.t_s);
        if (!q) continue;
        const double gap = std::hypot(s.state.x_m - q->x_m, s.state.y_m - q->y_m) - ra - rb;
        if (!(gap < least)) continue;
        least = gap;
        if (gap >= job.separation_m - kSeparationTolerance_m) continue;
        r.separation_ok = false;
        r.first_separation_violation = Format(
            "%s and %s come %s %.3f m at t = %.1f s (their closest), closer than the separation "
            "of %.3g m",
            Machine(job, std::min(a, b)).c_str(), Machine(job, std::max(a, b)).c_str(),
            gap < 0.0 ? "into contact, their enclosing circles overlapping by" : "to",
            std::fabs(gap), s.t_s, job.separation_m);
      }
    }
  }
  if (std::isfinite(least)) r.least_separation_m = least;
  if (!r.separation_ok) r.problems.push_back(r.first_separation_violation);
}

}  // namespace

bool JobCheckReport::ok() const {
  for (const bool b : machine_ok)
    if (!b) return false;
  return coverage_ok && green_ok && separation_ok;
}

JobCheckReport CheckSchedule(const Job& job, const std::vector<PlanRecord>& plans,
                             const JobCheckOptions& options) {
  JobCheckReport r;
  JudgeMachines(job, plans, &r);
  // The segment in force at each sample of each plan, read once for both.
  std::vector<std::vector<const PlanSegment*>> segment_of;
  for (const PlanRecord& p : plans) segment_of.push_back(SegmentOfEachSample(p));
  JudgeCoverage(job, plans, segment_of, options, &r);
  JudgeGreen(job, plans, segment_of, &r);
  JudgeSeparation(job, plans, &r);
  return r;
}

}  // namespace trowel::planner
