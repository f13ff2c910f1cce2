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
#include "planner/internal/pass_planner.h"
#include "planner/internal/plan_context.h"
#include "planner/ordering.h"
#include "planner/routes.h"
#include "planner/trajectory.h"

namespace trowel::planner {
namespace {

using internal::kInf;
using internal::kMopUpNoise_m2;
using internal::SiteSetting;

// Turning in place, the headland layout is tried only where the admissible centres have at most
// this many holes, each with an edging run of its own. Measured with 2 passes, duration over the
// ideal (PlanMetrics::ideal_duration_s), standard layout alone and with the headland layout tried
// too: l_shape (1 column) 1.753 and 1.232, curved_edge (1 column) 1.490 and 1.307, deck_with_holes
// (6 holes) 1.932 and 1.690. The warehouse bay (15 columns) kept the standard layout in both
// passes, and trying the headland layout there tripled the planning time.
constexpr size_t kMaxHeadlandHoles = 8;

// What a lift from one piece of the slab to another (Executor::Lift) costs in the plan's
// duration: an estimate of a crew or a crane setting the machine down elsewhere, not a measure.
constexpr double kLift_s = 300.0;

// How far outside the admissible centres a resumed run's logged pose may be and still be started
// from (at the nearest admissible centre): tracking noise, not a machine over an edge.
constexpr double kStartSnap_m = 0.01;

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

// Sets the plan's status (plan.h, PlanStatus) at the very end. Each pass is judged by the
// check's own measure of its coverage (CheckPlan with options.min_coverage; the planner's raster
// is shown beside it): one issue per pass short of it (how much, where, why; folded into the
// pass's "has no lanes" issue where there is one), and one for any other failure of the check.
void SetStatus(const coverage::Site& site, const std::vector<coverage::TimedPose>& poses,
               const coverage::Footprint& footprint, const std::vector<std::string>& short_why,
               const std::vector<int>& not_planned_issue, Plan* plan) {
  PlanMetrics& m = plan->metrics;
  const double need = plan->options.min_coverage;
  CheckOptions check_options;
  check_options.min_coverage_ratio = need;
  const CheckReport report = CheckPlan(site, RecordOf(*plan), check_options);
  // The coverage figures a plan claims are the check's, measured on its own replay of the
  // commands against its own reachable region (exact along rows 2 mm apart): the planner's
  // raster (5 cm cells) guides the mop-up, but cannot see the strip a disc kept off an edge
  // leaves, so it is kept only in the issues below.
  const PlanMetrics raster = m;
  if (report.passes.size() == m.passes.size()) {
    m.reachable_area_m2 = report.reachable_area_m2;
    m.covered_area_m2 = report.covered_area_m2;
    m.coverage_ratio = report.coverage_ratio;
    for (size_t k = 0; k < m.passes.size(); ++k) {
      m.passes[k].covered_area_m2 = report.passes[k].covered_area_m2;
      m.passes[k].coverage_ratio = report.passes[k].coverage_ratio;
      if (report.resumed) {
        m.passes[k].covered_before_m2 = report.passes_before[k].covered_area_m2;
        m.passes[k].covered_by_rest_m2 = report.passes_by_rest[k].covered_area_m2;
      }
    }
  }
  std::vector<std::string> shortfalls;
  // (The rest of a run may have nothing left to do; whether that is so is judged pass by pass.)
  if (plan->segments.empty() && !plan->resumed) {
    const std::string none = "the plan has no segment: the machine is not driven at all";
    plan->issues.push_back({-1, -1, none});
    shortfalls.push_back(none);
  }
  for (const PassMetrics& p : raster.passes) {
    const int k = p.pass;
    const bool checked = k < static_cast<int>(report.pass_coverage_ratio.size());
    const double ratio = checked ? report.pass_coverage_ratio[k] : p.coverage_ratio;
    if (ratio >= need) {  // the check's measure decides
      // What the pass left out on the way was finished later (by the mop-up): said so, so that
      // a complete plan does not read as one with holes.
      char finished[120];
      std::snprintf(finished, sizeof finished, " (finished all the same: pass %d covers %.2f %%)",
                    k + 1, 100.0 * ratio);
      for (PlanIssue& issue : plan->issues)
        if (issue.pass == k) issue.message += finished;
      continue;
    }
    // What the pass leaves, from its own trajectory on its own.
    // (A pass driven piece by piece is taken up again where the machine is set down.)
    std::vector<coverage::TimedPose> own;
    if (plan->resumed)  // with what was swept of it before
      for (const LoggedPose& q : plan->resumed->before.logged)
        if (q.pass == k)
          own.push_back({q.t_s, q.x_m, q.y_m, q.heading_rad, 0, own.empty() || q.after_gap});
    for (size_t i = 0; i < poses.size(); ++i) {
      const coverage::TimedPose& q = poses[i];
      if (q.pass != k) continue;
      const bool resumed = q.set_down || (i > 0 && poses[i - 1].pass != k && !own.empty());
      own.push_back({q.t_s, q.x_m, q.y_m, q.heading_rad, 0, resumed});
    }
    // Patches above raster noise (kMopUpNoise_m2), the largest three named by their centre.
    coverage::Region reachable = plan->coverage.region.reachable;
    if (plan->resumed) reachable = coverage::Without(reachable, plan->resumed->before.done);
    const coverage::Region left =
        own.empty() ? reachable : coverage::VerifyCoverage(reachable, own, footprint).uncovered;
    std::vector<std::pair<double, coverage::Point2>> patches;
    for (const coverage::PolygonWithHoles& patch : left) {
      const double area = coverage::Area(patch);
      if (area < kMopUpNoise_m2) continue;
      coverage::Point2 centre{0, 0};
      for (const coverage::Point2& q : patch.outer.points)
        centre = {centre.x_m + q.x_m, centre.y_m + q.y_m};
      const double n = static_cast<double>(std::max<size_t>(1, patch.outer.points.size()));
      patches.push_back({area, {centre.x_m / n, centre.y_m / n}});
    }
    std::stable_sort(patches.begin(), patches.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    std::string where = ", in slivers under 0.02 m2 each";
    if (!patches.empty()) {
      where = ", " + std::to_string(patches.size()) + " patch" + (patches.size() == 1 ? "" : "es") +
              " of at least 0.02 m2 (";
      for (size_t i = 0; i < patches.size() && i < 3; ++i) {
        char one[100];
        std::snprintf(one, sizeof one, "%s%.2f m2 about (%.1f, %.1f)", i == 0 ? "" : ", ",
                      patches[i].first, patches[i].second.x_m, patches[i].second.y_m);
        where += one;
      }
      where += patches.size() > 3 ? ", ...)" : ")";
    }
    char message[400];
    // (The planner's raster measures a rest's own samples alone: no figure to show beside the
    // check's, which counts what was done before.)
    char raster_figure[80] = "";
    if (!plan->resumed)
      std::snprintf(raster_figure, sizeof raster_figure, " (the planner's raster: %.2f %%)",
                    100.0 * p.coverage_ratio);
    std::snprintf(message, sizeof message,
                  "pass %d covers %.2f %% of the reachable slab%s, short of the %.2f %% asked: "
                  "%.2f m2 not covered%s",
                  k + 1, 100.0 * ratio, raster_figure, 100.0 * need,
                  std::max(0.0, (1.0 - ratio) * m.reachable_area_m2), where.c_str());
    std::string text = message;
    bool others = false;
    for (const PlanIssue& issue : plan->issues) others |= issue.pass == k;
    if (k < static_cast<int>(not_planned_issue.size()) && not_planned_issue[k] >= 0) {
      PlanIssue& issue = plan->issues[not_planned_issue[k]];
      issue.message += "; it " + text.substr(text.find("covers"));
      shortfalls.push_back(issue.message);
      continue;
    }
    if (k < static_cast<int>(short_why.size()) && !short_why[k].empty())
      text += ": " + short_why[k];
    else if (others)
      text += " (the issues above for this pass say why)";
    else
      text += ": the lanes, turns and mop-up left it unfinished";
    plan->issues.push_back({k, -1, text});
    shortfalls.push_back(text);
  }
  // Coverage is judged above, pass by pass; any other failure of the check is one more issue
  // (but for a plan without segments, which is said already).
  const bool other_failure =
      !plan->segments.empty() && !(report.replay_ok && report.sampling_ok && report.contact_ok &&
                                   report.turning_ok && report.labels_ok && report.figures_ok);
  if (other_failure || (!report.ok() && shortfalls.empty())) {
    std::string failed = "the check fails it";
    if (!report.first_violation.empty()) failed += ": " + report.first_violation;
    plan->issues.push_back({-1, -1, failed});
    shortfalls.push_back(failed);
  }
  if (shortfalls.empty()) {
    plan->status = PlanStatus::kComplete;
    char message[240];
    if (plan->resumed && plan->segments.empty())
      std::snprintf(message, sizeof message,
                    "complete: nothing is left to do: every pass covers at least %.2f %% of the "
                    "reachable slab with what was done before, and the check passes",
                    100.0 * need);
    else if (plan->resumed)
      std::snprintf(message, sizeof message,
                    "complete: every pass covers at least %.2f %% of the reachable slab with what "
                    "was done before, and the check passes",
                    100.0 * need);
    else
      std::snprintf(message, sizeof message,
                    "complete: every pass covers at least %.2f %% of the reachable slab and the "
                    "check passes",
                    100.0 * need);
    plan->status_message = message;
  } else {
    plan->status = PlanStatus::kIncomplete;
    plan->status_message = "incomplete: " + shortfalls.front();
    if (shortfalls.size() > 1)
      plan->status_message += " (and " + std::to_string(shortfalls.size() - 1) + " more)";
  }
}

// A slab with no room for the machine anywhere has no plan, not an empty one that starts off the
// slab (found by tests/fuzz/pipeline_fuzz with a slab smaller than the machine); and the machine
// is set down at the entry, so it must fit there: a centre outside the admissible region puts a
// disc off the slab or over an obstacle before the plan has begun (found by
// tests/fuzz/pipeline_fuzz with an entry on the slab's edge).
// @throws std::invalid_argument, naming the pour or the entry.
void CheckTheMachineFits(const coverage::Site& site, const coverage::Region& admissible,
                         const coverage::Footprint& footprint) {
  if (admissible.empty() || admissible.front().outer.points.empty()) {
    char message[300];
    std::snprintf(message, sizeof message,
                  ": the machine fits nowhere on this slab: it needs a circle of radius L + R2 = "
                  "%g m clear of the slab's edge and of every obstacle (grown by its clearance)",
                  footprint.reach_m());
    std::string text = message;
    // A slab smaller than the machine is most often one drawn in the wrong unit: say how small.
    const coverage::Box2 box = coverage::Bounds(site.pour.outer);
    const double x0 = box.min_x_m, x1 = box.max_x_m, y0 = box.min_y_m, y1 = box.max_y_m;
    if (!box.empty && std::min(x1 - x0, y1 - y0) < 2.0 * footprint.reach_m()) {
      char size[200];
      std::snprintf(size, sizeof size, "; the pour is only %.3g x %.3g m", x1 - x0, y1 - y0);
      text += size;
      // Degrees: a slab of a few hundred metres spans hundredths of one, away from (0, 0).
      if (x1 - x0 < 0.05 && y1 - y0 < 0.05 && std::max(std::fabs(x0), std::fabs(y0)) > 1.0 &&
          std::fabs(x0) <= 180.0 && std::fabs(x1) <= 180.0 && std::fabs(y0) <= 90.0 &&
          std::fabs(y1) <= 90.0)
        text += ": are its coordinates longitude and latitude? Site files are in metres";
    }
    throw std::invalid_argument(
        coverage::DescribeFeature(site.pour_feature_index, site.pour_name, "pour") + text);
  }
  if (site.entry && !coverage::Contains(admissible, {site.entry->x_m, site.entry->y_m}))
    throw std::invalid_argument(EntryNotAdmissible(site, footprint));
}

// A slab whose admissible centres are several pieces (apart where the slab is narrower than the
// machine, or an obstacle closes a gap) is planned piece by piece: all passes on the piece the
// machine starts on (`start`: the entry, or where a resumed run stands; without one the
// largest), then it is lifted (Executor::Lift) to the nearest piece not yet done, and so on. No
// drive joins two pieces, so a lift is the only way there; each costs kLift_s in the plan's
// duration. The pieces in that order.
std::vector<size_t> PieceOrder(const std::optional<coverage::Point2>& start,
                               const coverage::Region& admissible) {
  std::vector<size_t> pieces;
  std::vector<char> done(admissible.size(), 0);
  size_t first = 0;
  double largest = -1.0, nearest_start = kInf;
  // A start on no piece (a resumed run standing where it fits only facing as it does, at a
  // corridor's end: internal::FitsAtHeading) starts on the nearest.
  for (size_t i = 0; i < admissible.size(); ++i) {
    const double away = start ? internal::DistanceTo(admissible[i], *start) : kInf;
    const double area = coverage::Area(admissible[i]);
    if (away < nearest_start || (!start && area > largest)) {
      first = i;
      largest = area;
      nearest_start = away;
      if (away == 0.0) break;
    }
  }
  auto centre_of = [&](size_t i) {
    const coverage::Box2 b = coverage::Bounds(coverage::Region{admissible[i]});
    return coverage::Point2{0.5 * (b.min_x_m + b.max_x_m), 0.5 * (b.min_y_m + b.max_y_m)};
  };
  for (size_t next = first; pieces.size() < admissible.size();) {
    pieces.push_back(next);
    done[next] = 1;
    const coverage::Point2 at = centre_of(next);
    double nearest = kInf;
    for (size_t i = 0; i < admissible.size(); ++i) {
      if (done[i]) continue;
      const coverage::Point2 c = centre_of(i);
      const double d = std::hypot(c.x_m - at.x_m, c.y_m - at.y_m);
      if (d < nearest) nearest = d, next = i;
    }
  }
  return pieces;
}

// The coverage of `pour` (a piece of the admissible centres, or one with some holes left out)
// laid as if it were the slab, in the slab's sweep directions and with no clearance of its own
// (the admissible centres keep it); without the site's obstacles unless `keep_obstacles`. None
// where coverage lays nothing, or CGAL will not take the geometry.
std::optional<coverage::CoveragePlan> CoverageAsSlab(const coverage::Site& site,
                                                     const coverage::CoveragePlan& slab,
                                                     const coverage::Footprint& footprint,
                                                     const coverage::CoverageOptions& co,
                                                     const coverage::PolygonWithHoles& pour,
                                                     bool keep_obstacles) {
  coverage::Site virtual_site = site;
  virtual_site.pour = pour;
  if (!keep_obstacles) virtual_site.obstacles.clear();
  coverage::CoverageOptions vco = co;
  vco.clearance_m = 0.0;  // the virtual slab, the admissible centres, keeps the clearance
  vco.sweep_angle_rad = slab.passes.front().sweep_angle_rad;
  try {
    std::optional<coverage::CoveragePlan> plan =
        coverage::PlanCoverage(virtual_site, footprint, vco);
    if (plan->passes.size() != slab.passes.size()) plan.reset();
    return plan;
  } catch (const PlanCancelled&) {
    throw;
  } catch (const std::exception&) {
    return std::nullopt;  // nothing left inside the edging run, or geometry CGAL will not take
  }
}

// The coverage of a piece of the admissible centres as the headland layout sees it (with at most
// kMaxHeadlandHoles holes, or any number without turns in place): its lanes are those coverage
// lays on the piece as if it were the slab, so they stop a reach short of every edge, and each
// of the piece's holes gets an edging run (internal/pass_planner.h).
std::optional<coverage::CoveragePlan> HeadlandCoverage(const coverage::Site& site,
                                                       const PlanOptions& options,
                                                       const coverage::CoveragePlan& slab,
                                                       const coverage::Footprint& footprint,
                                                       const coverage::CoverageOptions& co,
                                                       const coverage::PolygonWithHoles& piece) {
  if ((piece.holes.size() > kMaxHeadlandHoles && options.rotation_in_place) || slab.passes.empty())
    return std::nullopt;
  // The admissible centres' outline and holes already keep a reach from every blockout and
  // obstacle, so the slab's own holes are left out, and the admissible centres' holes are the
  // virtual slab's blockouts: each gets an edging run of its own, and the lanes stop a reach
  // short of it. The obstacles stay, harmlessly (they lie inside those holes).
  return CoverageAsSlab(site, slab, footprint, co, piece, true);
}

// Cuts each lane that ends in a hole of `piece` (a small hole near its edge, left out of the
// flow layout's virtual slab) short of it, where the machine can be; drops one with less than
// 0.5 m left.
void CutLanesShortOfHoles(const coverage::PolygonWithHoles& piece, coverage::CoveragePlan* plan) {
  const coverage::Region centres{piece};
  for (coverage::PassPlan& pass : plan->passes) {
    std::vector<coverage::Lane> kept;
    for (coverage::Lane lane : pass.lanes) {
      const double len = lane.length_m();
      const double ux = (lane.end.x_m - lane.start.x_m) / len,
                   uy = (lane.end.y_m - lane.start.y_m) / len;
      auto at = [&](double t) {
        return coverage::Point2{lane.start.x_m + t * ux, lane.start.y_m + t * uy};
      };
      double a = 0.0, b = len;
      while (a < b && !coverage::Contains(centres, at(a))) a += 0.05;
      while (b > a && !coverage::Contains(centres, at(b))) b -= 0.05;
      if (b - a < 0.5) continue;
      const coverage::Point2 start = at(a), end = at(b);
      lane.start = start;
      lane.end = end;
      kept.push_back(lane);
    }
    pass.lanes = std::move(kept);
  }
}

// The coverage of a piece as the flow layout sees it: the headland layout's, with the piece's
// small holes (internal::SwervesRound) left out, so that its lanes run straight through where
// they are and swerve round them when driven. None where the piece has no small hole, or as
// CoverageAsSlab. The small holes, as rings of the admissible centres, go in *small.
std::optional<coverage::CoveragePlan> FlowCoverage(const coverage::Site& site,
                                                   const coverage::CoveragePlan& slab,
                                                   const coverage::Footprint& footprint,
                                                   const coverage::CoverageOptions& co,
                                                   const coverage::PolygonWithHoles& piece,
                                                   std::vector<coverage::Ring>* small) {
  small->clear();
  coverage::PolygonWithHoles virtual_pour{piece.outer, {}};
  for (const coverage::Ring& hole : piece.holes)
    (internal::SwervesRound(hole) ? *small : virtual_pour.holes).push_back(hole);
  if (small->empty() || slab.passes.empty()) return std::nullopt;
  // (The obstacles inside the small holes would stand in the virtual slab: they go.)
  std::optional<coverage::CoveragePlan> flow =
      CoverageAsSlab(site, slab, footprint, co, virtual_pour, false);
  if (flow) CutLanesShortOfHoles(piece, &*flow);
  return flow;
}

// Where the machine is set down on a piece of the admissible centres without an entry there: at
// the first lane of the first pass on the piece, or, without turns in place, on the headland
// layout's edging run.
dynamics::State SetDownOn(const SiteSetting& s, const coverage::PolygonWithHoles& piece,
                          const std::optional<coverage::CoveragePlan>& piece_inner) {
  dynamics::State at;
  if (!s.options.rotation_in_place && piece_inner) {
    // Without turns in place every pass begins with the edging run round the piece (the headland
    // layout), and a three-point turn needs room ahead or behind, which a corner of the centres
    // does not leave: the machine is set down in the middle of their longest outer edge, on the
    // edging run's line, facing along the run (the outer ring runs counter-clockwise, the
    // centres on its left).
    const auto& r = piece.outer.points;
    size_t longest = 0;
    auto length_of = [&](size_t i) {
      const coverage::Point2 a = r[i], b = r[(i + 1) % r.size()];
      return std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    };
    for (size_t i = 1; i < r.size(); ++i)
      if (length_of(i) > length_of(longest)) longest = i;
    const coverage::Point2 a = r[longest], b = r[(longest + 1) % r.size()];
    const double len = length_of(longest);
    const double ux = (b.x_m - a.x_m) / len, uy = (b.y_m - a.y_m) / len;
    at.x_m = 0.5 * (a.x_m + b.x_m) - internal::kEdgeInsetThreePoint_m * uy;
    at.y_m = 0.5 * (a.y_m + b.y_m) + internal::kEdgeInsetThreePoint_m * ux;
    at.heading_rad = std::atan2(uy, ux);
    return at;
  }
  // Where no pass has a lane on the piece, anywhere the machine fits: next to a corner of it.
  const coverage::Region centres{piece};
  const coverage::Point2 somewhere =
      internal::NearestAdmissible(centres, piece.outer.points.front());
  at.x_m = somewhere.x_m;
  at.y_m = somewhere.y_m;
  for (const auto& p : s.coverage.passes)
    for (const coverage::Lane& lane : p.lanes)
      if (s.admissible.size() == 1 ||
          internal::WithinRegion(centres, lane.start, internal::kStrayTolerance_m)) {
        at.x_m = lane.start.x_m;
        at.y_m = lane.start.y_m;
        at.heading_rad = lane.heading_rad();
        return at;
      }
  return at;
}

// For each pass, why it may fall short of options.min_coverage, where the planner knows (empty:
// it does not), and the issue already saying the pass has no lanes, if any; the shortfall itself
// is judged once, at the end, on the plan's own trajectory.
struct Shortfalls {
  std::vector<std::string> why;
  std::vector<int> not_planned_issue;
};

// Every pass of every piece, in PieceOrder; between pieces, a lift. Resuming a run (`resume`),
// the passes before its first are not driven, each other pass is driven without what was done
// of it before (internal::PassLeft), and a piece with nothing left is not lifted to.
void DrivePieces(const SiteSetting& s, const coverage::CoverageOptions& co,
                 const std::vector<size_t>& pieces, std::optional<coverage::CoveragePlan> inner,
                 const Resumption* resume, Executor& ex, Plan* plan, Shortfalls* shortfalls) {
  const coverage::Region& admissible = s.admissible;
  // An empty raster of the piece's reachable region, copied for each pass verified as it is
  // driven.
  coverage::TrajectoryCoverage blank(plan->coverage.region.reachable, s.footprint);
  std::optional<coverage::CoveragePlan> flow;
  std::vector<coverage::Ring> small_holes;
  for (size_t piece_index = 0; piece_index < pieces.size(); ++piece_index) {
    const coverage::PolygonWithHoles& piece = admissible[pieces[piece_index]];
    const coverage::Region piece_reachable =
        pieces.size() > 1
            ? coverage::ReachableFrom({piece}, plan->coverage.region.reachable, s.footprint)
            : plan->coverage.region.reachable;
    // What is left of each pass on the piece, resuming a run.
    std::vector<std::optional<internal::PassLeft>> left(s.pass_count);
    bool any_left = !resume;
    for (int k = 0; resume && k < s.pass_count; ++k) {
      if (k < resume->first_pass) continue;
      // A pass the interrupted plan had done with, short of the target, is done with where the
      // log holds about what the plan said (its raster reads up to 0.2 % below the exact
      // measure: 0.3 % is allowed).
      double enough = internal::kMopUpTargetRatio;
      const bool plan_done_with_it =
          std::none_of(resume->continuation.begin(), resume->continuation.end(),
                       [k](const PlanSegment& g) { return g.pass == k; });
      if (pieces.size() == 1 && plan_done_with_it &&
          k < static_cast<int>(resume->plan_pass_ratios.size()) &&
          resume->plan_pass_ratios[k] < s.options.min_coverage)
        enough = resume->plan_pass_ratios[k] - 0.003;
      left[k] = internal::LeftOf(s, resume->before, piece_reachable, k, enough);
      if (left[k]->finished && enough < internal::kMopUpTargetRatio && shortfalls->why[k].empty()) {
        char why[200];
        std::snprintf(why, sizeof why,
                      "the interrupted plan itself left the pass there (it says %.2f %%), and the "
                      "log holds as much of it: the rest drives no more of it",
                      100.0 * resume->plan_pass_ratios[k]);
        shortfalls->why[k] = why;
      }
      any_left |= !left[k]->finished;
    }
    if (!any_left) continue;
    if (piece_index > 0) {
      inner = HeadlandCoverage(s.site, s.options, s.coverage, s.footprint, co, piece);
      const dynamics::State to = SetDownOn(s, piece, inner);
      const Executor::Mark before_lift = ex.mark();
      if (Moved lifted = ex.Lift(to, kLift_s, 0); lifted) {
        ++plan->metrics.lift_count;
      } else {
        ex.Rollback(before_lift);
        char where[120];
        std::snprintf(where, sizeof where,
                      "the piece of the slab about (%.1f, %.1f) is left out: ", to.x_m, to.y_m);
        for (int k = 0; k < s.pass_count; ++k)
          plan->issues.push_back({k, -1, where + lifted.why()});
        continue;
      }
    }
    if (pieces.size() > 1) blank = coverage::TrajectoryCoverage(piece_reachable, s.footprint);
    if (s.options.rotation_in_place)
      flow = FlowCoverage(s.site, s.coverage, s.footprint, co, piece, &small_holes);
    for (int k = 0; k < s.pass_count; ++k) {
      if (resume && (k < resume->first_pass || left[k]->finished)) continue;
      std::optional<internal::PassScope> scope;
      // Resuming: the pass's lanes only where something is left, its raster holding what was.
      std::optional<coverage::CoveragePlan> inner_left, flow_left;
      std::optional<coverage::PassPlan> lanes_left;
      if (left[k]) {
        const internal::PassLeft& l = *left[k];
        lanes_left = internal::LanesLeft(s.coverage.passes[k], l.patches, s.lane_spacing);
        if (inner) {
          inner_left = inner;
          inner_left->passes[k] = internal::LanesLeft(inner->passes[k], l.patches, s.lane_spacing);
        }
        if (flow) {
          flow_left = flow;
          flow_left->passes[k] = internal::LanesLeft(flow->passes[k], l.patches, s.lane_spacing);
          CutLanesShortOfHoles(piece, &*flow_left);
        }
        // The interrupted plan is a layout of each pass it still holds segments of: taken up in
        // the interrupted pass, and played from its start in a later one (routed to), where the
        // layouts planned afresh can lose (a later pass planned from elsewhere without turns in
        // place fell short on a seeded random site).
        const bool continuing =
            piece_index == 0 && (k == resume->first_pass || pieces.size() == 1) &&
            std::any_of(resume->continuation.begin(), resume->continuation.end(),
                        [k](const PlanSegment& g) { return g.pass == k; });
        scope.emplace(internal::PassScope{piece_index, k, piece, inner_left, l.raster, flow_left,
                                          small_holes, *lanes_left, &l.patches,
                                          continuing ? resume : nullptr});
      } else {
        scope.emplace(internal::PassScope{piece_index, k, piece, inner, blank, flow, small_holes,
                                          s.coverage.passes[k], nullptr, nullptr});
      }
      internal::PassOutcome pass = internal::PassPlanner(s, *scope, ex).Plan();
      if (pass.not_planned_issue >= 0)
        shortfalls->not_planned_issue[k] =
            static_cast<int>(plan->issues.size()) + pass.not_planned_issue;
      if (!pass.short_why.empty()) shortfalls->why[k] = pass.short_why;
      plan->issues.insert(plan->issues.end(), pass.issues.begin(), pass.issues.end());
      plan->metrics.lane_count += pass.lanes;
      plan->metrics.turn_count += pass.turns;
    }
  }
}

// To the site's exit, if it has one, at the end of the last pass.
void DriveToExit(const SiteSetting& s, Executor& ex, Plan* plan) {
  const coverage::Site& site = s.site;
  if (!site.exit) return;
  const int last = s.pass_count - 1;
  const Route out = internal::RouteFrom(
      ex, s, {site.exit->x_m, site.exit->y_m, site.exit_heading_rad.value_or(0.0)},
      site.exit_heading_rad.has_value());
  if (!out.found) {
    plan->issues.push_back({last, -1, "the exit cannot be reached: " + out.message});
    return;
  }
  const Executor before_exit = ex;
  Moved there = internal::Follow(ex, s, out, SegmentRole::kTransit, last, s.v_max);
  if (there && site.exit_heading_rad)
    there = ex.RotateTo(*site.exit_heading_rad, SegmentRole::kTransit, last);
  if (!there) {
    ex = before_exit;
    plan->issues.push_back({last, -1, "the exit is not reached: " + there.why()});
  }
}

// The plan's trajectory as timed poses for coverage, each with its pass; a lift's end sample is
// set down, not driven to.
std::vector<coverage::TimedPose> PosesOf(const Plan& plan) {
  std::vector<coverage::TimedPose> poses;
  poses.reserve(plan.trajectory.size());
  for (size_t i = 0; i < plan.trajectory.size(); ++i) {
    const auto& q = plan.trajectory[i];
    poses.push_back({q.t_s, q.state.x_m, q.state.y_m, q.state.heading_rad, plan.sample_pass[i]});
  }
  for (const PlanSegment& seg : plan.segments) {
    if (seg.role != SegmentRole::kLift) continue;
    const double end_s = seg.start_s + seg.duration_s;
    const auto it =
        std::lower_bound(poses.begin(), poses.end(), end_s - 1e-9,
                         [](const coverage::TimedPose& q, double t) { return q.t_s < t; });
    if (it != poses.end()) it->set_down = true;
  }
  return poses;
}

// The planner's own measure of the plan (its raster), replaced by the check's in SetStatus.
void MeasureCoverage(const std::vector<coverage::TimedPose>& poses,
                     const coverage::Footprint& footprint, int pass_count, Plan* plan) {
  const coverage::CoverageReport covered =
      coverage::VerifyCoverage(plan->coverage.region.reachable, poses, footprint);
  PlanMetrics& m = plan->metrics;
  m.pour_area_m2 = plan->coverage.region.pour_area_m2;
  m.reachable_area_m2 = plan->coverage.region.reachable_area_m2;
  m.edge_band_area_m2 = plan->coverage.region.edge_band_area_m2;
  m.covered_area_m2 = covered.covered_area_m2;
  m.coverage_ratio = covered.coverage_ratio;
  for (int k = 0; k < pass_count; ++k) {
    PassMetrics pm{k, 0.0, 0.0};
    for (const auto& p : covered.passes)
      if (p.pass == k) pm = {k, p.covered_area_m2, p.coverage_ratio};
    m.passes.push_back(pm);
  }
  for (size_t i = 1; i < plan->trajectory.size(); ++i)
    m.path_length_m +=
        std::hypot(plan->trajectory[i].state.x_m - plan->trajectory[i - 1].state.x_m,
                   plan->trajectory[i].state.y_m - plan->trajectory[i - 1].state.y_m);
  m.duration_s = plan->trajectory.empty() ? 0.0 : plan->trajectory.back().t_s;
}

}  // namespace

bool PlanOptions::IsValid(std::string* error, Fault* fault) const {
  auto fail = [&](Option option, const char* field, const std::string& what) {
    if (error) *error = std::string(field) + " " + what;
    if (fault) *fault = {option, what};
    return false;
  };
  auto got = [](double v) {
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, ", got %.6g", v);
    return std::string(buffer);
  };
  if (passes < 1 || passes > 32)
    return fail(Option::kPasses, "passes", "must be between 1 and 32" + got(passes));
  if (!std::isfinite(overlap) || overlap < 0.0 || overlap >= 1.0)
    return fail(Option::kOverlap, "overlap", "must be in [0, 1)" + got(overlap));
  // Beyond a full turn an angle is all but surely in the wrong unit: refused, not wrapped.
  if (sweep_angle_rad && !(std::fabs(*sweep_angle_rad) <= 2.0 * dynamics::kPi))
    return fail(Option::kSweepAngle, "sweep_angle_rad",
                "must be within a full turn, [-2 pi, 2 pi] rad" + got(*sweep_angle_rad));
  if (lane_speed_mps && (!std::isfinite(*lane_speed_mps) || !(*lane_speed_mps > 0.0)))
    return fail(Option::kLaneSpeed, "lane_speed_mps",
                "must be a positive number" + got(*lane_speed_mps));
  if (!std::isfinite(min_coverage) || !(min_coverage > 0.0) || min_coverage > 1.0)
    return fail(Option::kMinCoverage, "min_coverage",
                "must be in (0, 1], the fraction of the reachable region each pass must cover" +
                    got(min_coverage));
  if (!std::isfinite(clearance_m) || clearance_m < 0.01 || clearance_m > 0.5)
    return fail(Option::kClearance, "clearance_m",
                "must be in [0.01, 0.5] m, the least distance every disc keeps from the slab's "
                "edges and obstacles" +
                    got(clearance_m));
  // The simulator's own check, the step alone first so that the fault is the right option's.
  std::string why;
  auto what_of = [&why](const std::string& key) {
    return why.rfind(key + " ", 0) == 0 ? why.substr(key.size() + 1) : why;
  };
  if (!dynamics::SimulationOptions{step_s, 0.0}.IsValid(&why))
    return fail(Option::kStep, "step_s", what_of("step_s") + got(step_s));
  if (!dynamics::SimulationOptions{step_s, sample_period_s}.IsValid(&why))
    return fail(Option::kSamplePeriod, "sample_period_s",
                what_of("sample_period_s") + got(sample_period_s));
  if (sample_period_s > 0.1 + 1e-12)
    return fail(Option::kSamplePeriod, "sample_period_s",
                "must be at most 0.1 s (the plan format, docs/formats.md)" + got(sample_period_s));
  return true;
}

coverage::Footprint CoverageFootprintOf(const dynamics::Machine& m) {
  coverage::Footprint f;
  f.disc_radius_m = m.ring_outer_radius_m;
  f.half_spacing_m = m.disc_half_spacing_m;
  return f;
}

namespace {

// The options in force: valid, and a lane speed the machine can drive.
// @throws std::invalid_argument otherwise.
double LaneSpeedOf(const dynamics::Machine& machine, const PlanOptions& options) {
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
  return lane_speed;
}

coverage::CoverageOptions CoverageOptionsOf(const PlanOptions& options,
                                            internal::Progress& progress) {
  coverage::CoverageOptions co;
  co.passes = options.passes;
  co.overlap = options.overlap;
  co.cross_passes = options.cross_passes;
  co.sweep_angle_rad = options.sweep_angle_rad;
  // The planner drives its own turns (quarter turns and links) and mops up what they leave, so
  // coverage's perimeter runs and lane-swath estimate are not used: the trajectory is verified.
  co.perimeter_runs = false;
  co.verify_lanes = false;
  co.checkpoint = [&progress]() { progress.Poll(); };
  co.clearance_m = options.clearance_m;
  return co;
}

RouteOptions RouteOptionsOf(const dynamics::Machine& machine, const PlanOptions& options) {
  RouteOptions ro;
  ro.speed_mps = dynamics::MaxSpeed(machine);
  ro.yaw_rate_radps = dynamics::MaxYawRate(machine);
  // Turning in place the machine stops on a route's corners exactly; a three-point turn ends
  // there to a few millimetres, so without it routes keep the router's usual margin.
  ro.margin_m = options.rotation_in_place ? 0.0 : RouteOptions{}.margin_m;
  return ro;
}

// Start: where a resumed run stands, the entry pose, or set down on the first piece.
dynamics::State StartOf(const SiteSetting& s, const coverage::PolygonWithHoles& first_piece,
                        const std::optional<coverage::CoveragePlan>& inner,
                        const Resumption* resume) {
  if (resume) {
    dynamics::State start = resume->start;
    start.u_mps = start.w_mps = start.omega_radps = 0.0;
    return start;
  }
  if (!s.site.entry) return SetDownOn(s, first_piece, inner);
  dynamics::State start;
  start.x_m = s.site.entry->x_m;
  start.y_m = s.site.entry->y_m;
  start.heading_rad = s.site.entry->heading_rad;
  return start;
}

// The executor the plan is laid with, at the start.
Executor ExecutorAt(const SiteSetting& s, const dynamics::State& start) {
  Executor ex(s.machine, start, s.options.step_s);
  if (!s.options.rotation_in_place) ex.ForbidTurnsInPlace(s.inside);
  // Every move is kept only if its simulated samples stay on the admissible centres: a leg aimed
  // along a clear line but driven with a heading error, or a short move that ends before a
  // turn's slip has died out, is caught where it happens, and the caller tries another way or
  // leaves that part out (and says so). The planned clearance is then kept by construction.
  ex.Confine(s.confined);
  // The executor keeps the samples of what it lays: the mop-up verifies them, and they are the
  // plan's trajectory.
  ex.RecordSamples(s.options.sample_period_s);
  return ex;
}

// The plan's segments and trajectory from the executor, verified: coverage, the check, the
// plan's status and its figures.
void Finish(const SiteSetting& s, const Executor& ex, const Shortfalls& shortfalls,
            std::chrono::steady_clock::time_point clock_start, Plan* plan) {
  plan->segments = ex.segments();
  s.progress.Report(0.85, "simulation");
  plan->trajectory = ex.samples();
  // The pass of each sample: that of the segment in force over the step leading to it.
  plan->sample_pass = SamplePasses(plan->segments, plan->trajectory);

  s.progress.Report(0.9, "verification");
  const std::vector<coverage::TimedPose> poses = PosesOf(*plan);
  MeasureCoverage(poses, s.footprint, s.pass_count, plan);

  s.progress.Report(0.95, "check");
  SetStatus(s.site, poses, s.footprint, shortfalls.why, shortfalls.not_planned_issue, plan);
  PlanMetrics& m = plan->metrics;
  // On the reachable area as the check measured it, as the coverage figures are.
  m.ideal_duration_s = s.pass_count * m.reachable_area_m2 / (s.lane_spacing * s.v_max);
  m.lower_bound_duration_s =
      LowerBoundDuration_s(s.machine, s.options.min_coverage * m.reachable_area_m2, s.pass_count);
  m.planning_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  s.progress.Report(1.0, "done");
}

// A resumed run must stand where the machine fits, on a pass the plan has.
// @throws std::invalid_argument saying where it stands.
void CheckTheRestFits(const Resumption& resume,
                      const std::function<bool(const dynamics::State&)>& fits,
                      const coverage::Footprint& footprint, int passes) {
  if (resume.first_pass < 0 || resume.first_pass >= passes)
    throw std::invalid_argument("the run was on pass " + std::to_string(resume.first_pass + 1) +
                                ", but the plan has " + std::to_string(passes) + " passes");
  const dynamics::State& q = resume.start;
  if (!std::isfinite(q.x_m) || !std::isfinite(q.y_m) || !std::isfinite(q.heading_rad) || !fits(q)) {
    char message[300];
    std::snprintf(message, sizeof message,
                  "the machine stands at (%.3f, %.3f), closer than its reach (L + R2 = %g m) to "
                  "the slab's edge or to an obstacle (with the planned clearance): a disc is off "
                  "the slab or over the obstacle; move it clear and log its pose",
                  q.x_m, q.y_m, footprint.reach_m());
    throw std::invalid_argument(message);
  }
}

// PlanSite and PlanRest: a plan from the entry, or from where a resumed run stands.
Plan PlanFrom(const coverage::Site& site, const dynamics::Machine& machine,
              const PlanOptions& options, const Resumption* resume,
              const PlanProgress& progress_callback) {
  const auto clock_start = std::chrono::steady_clock::now();
  const double lane_speed = LaneSpeedOf(machine, options);
  internal::Progress progress(progress_callback);
  Plan plan;
  plan.site_name = site.name;
  plan.machine = machine;
  plan.options = options;
  plan.lane_speed_mps = lane_speed;
  if (resume) plan.resumed = *resume;

  progress.Report(0.0, "coverage");
  const coverage::Footprint footprint = CoverageFootprintOf(machine);
  const coverage::CoverageOptions co = CoverageOptionsOf(options, progress);
  plan.coverage = coverage::PlanCoverage(site, footprint, co);
  const coverage::Region& admissible = plan.coverage.region.admissible_centres;
  CheckTheMachineFits(site, admissible, footprint);
  // Tracking noise puts a machine standing on the edge of the admissible centres (at a lane's
  // end, say) a few millimetres either side of it: within kStartSnap_m outside, the rest starts
  // at the admissible centre nearest to the logged pose.
  const std::function<bool(const dynamics::State&)> fits =
      internal::FitsAtHeading(site, footprint, options.clearance_m, admissible);
  Resumption snapped;
  if (resume && !coverage::Contains(admissible, {resume->start.x_m, resume->start.y_m}) &&
      std::isfinite(resume->start.x_m) && std::isfinite(resume->start.y_m)) {
    const coverage::Point2 logged{resume->start.x_m, resume->start.y_m};
    const coverage::Point2 in = internal::NearestAdmissible(admissible, logged);
    if (std::hypot(in.x_m - logged.x_m, in.y_m - logged.y_m) <= kStartSnap_m) {
      snapped = *resume;
      snapped.start.x_m = in.x_m;
      snapped.start.y_m = in.y_m;
      resume = &snapped;
      plan.resumed = snapped;
    }
  }
  // (Further out, a machine in a corridor's end, where it fits only facing as it does, is taken
  // as it stands: a shuttle takes it on from there.)
  if (resume)
    CheckTheRestFits(*resume, fits, footprint, static_cast<int>(plan.coverage.passes.size()));
  std::optional<coverage::Point2> start_at;
  if (resume)
    start_at = coverage::Point2{resume->start.x_m, resume->start.y_m};
  else if (site.entry)
    start_at = coverage::Point2{site.entry->x_m, site.entry->y_m};
  const std::vector<size_t> pieces = PieceOrder(start_at, admissible);
  std::optional<coverage::CoveragePlan> inner =
      HeadlandCoverage(site, options, plan.coverage, footprint, co, admissible[pieces.front()]);

  progress.Report(0.15, "routes");
  const RouteOptions ro = RouteOptionsOf(machine, options);
  const RoutePlanner router(admissible, ro);
  RouteTimes times(router);
  const double v_max = dynamics::MaxSpeed(machine), yaw_max = dynamics::MaxYawRate(machine);
  const SiteSetting s{
      site,
      options,
      machine,
      footprint,
      plan.coverage,
      admissible,
      v_max,
      lane_speed,
      coverage::LaneSpacing_m(footprint, {options.overlap}),
      yaw_max,
      dynamics::TimeConstantsOf(machine, *dynamics::Allocate(machine, v_max, 0.0, nullptr)).surge_s,
      dynamics::TimeConstantsOf(machine, *dynamics::Allocate(machine, 0.0, yaw_max, nullptr)).yaw_s,
      ro,
      router,
      times,
      progress,
      static_cast<int>(plan.coverage.passes.size()),
      pieces.size(),
      [&admissible](const dynamics::State& q) {
        return coverage::Contains(admissible, {q.x_m, q.y_m});
      },
      [&admissible](const dynamics::State& q) {
        return internal::WithinRegion(admissible, {q.x_m, q.y_m}, internal::kStrayTolerance_m);
      },
      fits};
  plan.start = StartOf(s, admissible[pieces.front()], inner, resume);
  Executor ex = ExecutorAt(s, plan.start);

  Shortfalls shortfalls{std::vector<std::string>(s.pass_count), std::vector<int>(s.pass_count, -1)};
  for (int k = 0; resume && k < resume->first_pass; ++k)
    shortfalls.why[k] = "the run went on to pass " + std::to_string(resume->first_pass + 1) +
                        " before it was finished, and the rest does not go back to an earlier "
                        "pass";
  DrivePieces(s, co, pieces, std::move(inner), resume, ex, &plan, &shortfalls);
  // (A resumed run with nothing left does not drive to the exit either: it is there already, or
  // the operator takes it off.)
  if (!resume || !ex.segments().empty()) DriveToExit(s, ex, &plan);
  Finish(s, ex, shortfalls, clock_start, &plan);
  return plan;
}

}  // namespace

Plan PlanSite(const coverage::Site& site, const dynamics::Machine& machine,
              const PlanOptions& options, const PlanProgress& progress) {
  return PlanFrom(site, machine, options, nullptr, progress);
}

Plan PlanRest(const coverage::Site& site, const dynamics::Machine& machine,
              const PlanOptions& options, const Resumption& resume, const PlanProgress& progress) {
  return PlanFrom(site, machine, options, &resume, progress);
}

const char* PlanStatusName(PlanStatus s) {
  return s == PlanStatus::kComplete ? "complete" : "incomplete";
}

double LowerBoundDuration_s(const dynamics::Machine& machine, double area_m2, int passes) {
  const double r2 = machine.ring_outer_radius_m, l = machine.disc_half_spacing_m;
  // What the two discs cover standing still: two circles of radius R2, 2L apart (less their
  // lens where they overlap).
  double standing_m2 = 2.0 * dynamics::kPi * r2 * r2;
  if (l < r2) {
    const double d = 2.0 * l;
    standing_m2 -=
        2.0 * r2 * r2 * std::acos(d / (2.0 * r2)) - 0.5 * d * std::sqrt(4.0 * r2 * r2 - d * d);
  }
  const double rate_m2ps = 2.0 * r2 * dynamics::DiscSpeedSumBound(machine);
  if (!(rate_m2ps > 0.0) || !std::isfinite(rate_m2ps)) return 0.0;
  return passes * std::max(0.0, area_m2 - standing_m2) / rate_m2ps;
}

PlanRecord RecordOf(const Plan& plan) {
  return {plan.machine,
          plan.options.step_s,
          plan.options.passes,
          plan.segments,
          plan.trajectory,
          plan.options.rotation_in_place,
          plan.options.clearance_m,
          std::nullopt,  // the plan's figures are being taken from this check
          plan.resumed ? std::optional<CoveredBefore>(plan.resumed->before) : std::nullopt,
          plan.resumed
              ? std::optional<PlanRecord::Resumed>(PlanRecord::Resumed{
                    plan.resumed->resumed_at_s, plan.resumed->first_pass, plan.resumed->start.x_m,
                    plan.resumed->start.y_m, plan.resumed->start.heading_rad})
              : std::nullopt};
}

}  // namespace trowel::planner
