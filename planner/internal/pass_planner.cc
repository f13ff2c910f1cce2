#include "planner/internal/pass_planner.h"

#include <algorithm>
#include <cmath>

#include "coverage/verification.h"

namespace trowel::planner::internal {

using coverage::Lane;

namespace {

// A lane that ends in a U-turn stops running straight this far before its end: the turn's own
// sweep (the discs swing forward round the centre as it yaws) finishes the lane's last stretch.
// Measured on the rectangle: per-pass coverage stays 99.99–100 % (0.45 m starts to leave patches).
constexpr double kUTurnEarly_m = 0.3;

// Larger patches get a mop-up target every reach across them, not only at their centre (about
// what one full turn in place finishes of a patch it is in: half the disc of radius L + R2 on the
// reference machine).
constexpr double kMopUpOneTurn_m2 = 1.25;

}  // namespace

bool Better(const PassCandidate& a, const PassCandidate& b) {
  const bool done = a.ratio >= kMopUpTargetRatio, other_done = b.ratio >= kMopUpTargetRatio;
  if (done != other_done) return done;
  return done ? a.end.time_s() < b.end.time_s() : a.ratio > b.ratio;
}

PassPlanner::PassPlanner(const SiteSetting& setting, const PassScope& scope, Executor& ex)
    : s_(setting),
      scope_(scope),
      k_(scope.k),
      ex_(ex),
      before_pass_(ex),
      here_{ex.state().x_m, ex.state().y_m, ex.state().heading_rad},
      pass_first_sample_(ex.samples().size()),
      pass_coverage_(scope.blank),
      fed_(ex.samples().size()) {
  const coverage::Site& site = s_.site;
  if (k_ + 1 == s_.pass_count && site.exit)
    finish_ = coverage::Pose2{site.exit->x_m, site.exit->y_m, site.exit_heading_rad.value_or(0.0)};
}

// Lanes end with quarter turns, which finish a lane's end where it meets the slab edge square
// on; where it meets it at a slant, or round a column, a little is left. The pass is driven and
// verified, and the patches it leaves are finished in one of two ways, whichever is faster of
// those that finish the pass: a mop-up after the pass, or the pass driven again with a full turn
// in place at each patch ordered in among the strips, which saves the trip back but may run
// strips other ways and so leave other patches, mopped up in turn. Then the headland layout,
// where the piece has one; without turns in place it is the only layout but the shuttle.
PassOutcome PassPlanner::Plan() {
  s_.progress.Report(s_.PassProgress(scope_.piece_index, k_, 0.0), s_.PassStage(k_));
  PassOutcome out;
  const Strips strips = StripsOf(scope_.lanes, s_.admissible);
  out.issues = strips.issues;

  std::optional<PassCandidate> kept;
  // Without turns in place the standard layout is not planned: its lanes end on the boundary of
  // the admissible centres, with no room for a three-point turn.
  if (s_.options.rotation_in_place) {
    std::vector<coverage::Point2> patches;
    kept = Standard(strips, &patches);
    if (!patches.empty()) {
      PassCandidate spins = WithSpins(strips, patches);
      if (Better(spins, *kept)) kept = std::move(spins);
    }
  }
  std::string no_headland =
      "without turns in place it needs the headland layout, and this pass has none (no lanes "
      "inside the edging run, or a strip that cannot be reached)";
  if (std::optional<PassCandidate> headland =
          scope_.inner ? Headland(*scope_.inner, false, &no_headland) : std::nullopt;
      headland && (!kept || Better(*headland, *kept)))
    kept = std::move(headland);
  // The flow layout is given up as soon as it runs past the end of a candidate that finishes
  // the pass: it could no longer be Better (time only grows), so the plan is the same.
  losing_after_s_ = kept && kept->ratio >= kMopUpTargetRatio ? kept->end.time_s() : kInf;
  std::optional<PassCandidate> flow =
      scope_.flow ? Headland(*scope_.flow, true, nullptr) : std::nullopt;
  losing_after_s_ = kInf;
  if (flow && (!kept || Better(*flow, *kept))) kept = std::move(flow);
  // The continued layout is the plan the site already took: where the interrupted plan itself
  // left the pass short (a corridor's ends without turns in place), the continued layout
  // finishes the pass when it covers what that plan said (to 0.3 %: the raster reads up to 0.2 %
  // below the exact measure), and is kept where it is the faster (on the narrow strip another
  // layout covered 0.4 % more in 500 s more).
  if (std::optional<PassCandidate> continued = scope_.continuing ? Continued() : std::nullopt;
      continued) {
    const std::vector<double>& said = scope_.continuing->plan_pass_ratios;
    const bool as_planned = k_ < static_cast<int>(said.size()) &&
                            said[k_] < s_.options.min_coverage &&
                            continued->ratio >= said[k_] - 0.003;
    // Nor is it given up for 0.1 % more of the pass, or for finishing it where the continued
    // layout comes within 0.1 % of finishing: on seeded random sites without turns in place the
    // other layout covered 0.02 % more in 500 s more, and 0.04 % more (0.9971 against 0.9967)
    // in 1,200 s more.
    const bool faster = kept && continued->end.time_s() < kept->end.time_s();
    if (!kept || Better(*continued, *kept) || (as_planned && kept->ratio < kMopUpTargetRatio) ||
        (as_planned && faster) ||
        (faster && continued->ratio >= std::min(kept->ratio, kMopUpTargetRatio) - 0.001))
      kept = std::move(continued);
  }

  // Without turns in place and with no lane driven, a corridor can still be shuttled. What the
  // headland layout did drive (an edging run that got part of the way round) is kept if the
  // shuttle does not apply: a pass is never dropped for what it could not do.
  if (!s_.options.rotation_in_place && (!kept || kept->drive.lanes == 0)) {
    if (std::optional<PassCandidate> shuttled = Shuttled()) {
      // What a shuttled pass cannot finish (the corridor's ends, where finishing needs the
      // machine square to the end); the shortfall itself is reported at the end.
      if (shuttled->ratio < s_.options.min_coverage)
        out.short_why =
            "the rest (a corridor's ends, which need the machine square to them) cannot be "
            "reached without turning in place, and is left for the edger";
      kept = std::move(shuttled);
    } else {
      out.not_planned_issue = static_cast<int>(out.issues.size());
      out.issues.push_back({k_, -1,
                            "pass " + std::to_string(k_ + 1) + " has no lanes: " + no_headland +
                                "; nor is the slab a corridor to shuttle along"});
    }
  }
  ex_ = kept ? kept->end : before_pass_;
  if (kept) {
    out.issues.insert(out.issues.end(), kept->drive.issues.begin(), kept->drive.issues.end());
    out.lanes = kept->drive.lanes;
    out.turns = kept->drive.turns;
  }
  return out;
}

PassCandidate PassPlanner::Standard(const Strips& strips, std::vector<coverage::Point2>* patches) {
  StartOver();
  Drive d = DriveTour(StopsOf(Order(strips.tour_ways, here_), {}), strips, false);
  double ratio = 0.0;
  *patches = PatchesLeft(&ratio);
  ratio = MopUp(patches, ratio);
  return Candidate(std::move(d), ratio);
}

PassCandidate PassPlanner::WithSpins(const Strips& strips,
                                     const std::vector<coverage::Point2>& patches) {
  std::vector<CellWays> stops = strips.tour_ways;
  std::vector<coverage::Point2> spin_at;
  for (const coverage::Point2& p : patches) {
    bool near_another = false;
    for (const coverage::Point2& q : spin_at)
      near_another |= std::hypot(p.x_m - q.x_m, p.y_m - q.y_m) < 0.5 * s_.footprint.reach_m();
    if (near_another || s_.times.Time(here_, {p.x_m, p.y_m, 0.0}, false) == kInf) continue;
    // Any heading will do: four ways, arriving and leaving square to the site frame.
    CellWays w;
    for (int q = 0; q < 4; ++q) {
      const coverage::Pose2 pose{p.x_m, p.y_m, 0.5 * dynamics::kPi * q};
      w.entry.push_back(pose);
      w.exit.push_back(pose);
    }
    stops.push_back(std::move(w));
    spin_at.push_back(p);
  }
  const Tour with_spins = Order(stops, here_);
  StartOver();
  Drive d = DriveTour(StopsOf(with_spins, spin_at), strips, false);
  const double ratio = MopUp();
  return Candidate(std::move(d), ratio);
}

std::optional<PassCandidate> PassPlanner::Shuttled() {
  StartOver();
  // (Not shuttled either where a move of the shuttle leaves the corridor.)
  if (!Shuttle()) return std::nullopt;
  Drive d;
  d.lanes = 2;
  d.turns = 2;
  const double ratio = MopUp();
  return Candidate(std::move(d), ratio);
}

Tour PassPlanner::Order(const std::vector<CellWays>& ways, const coverage::Pose2& from) {
  const auto hop = [&](const coverage::Pose2& a, const coverage::Pose2& b) {
    s_.progress.Poll();
    return s_.times.Time(a, b, true);
  };
  // No route is faster than the straight one, obstacles or not: no polyline is shorter, and none
  // turns less (its legs' bearings must include, or surround by more than a half turn, the
  // bearing from a to b, so its headings sweep at least from a's heading round to that bearing
  // and on to b's). In the open it is the route itself.
  const auto hop_bound = [&](const coverage::Pose2& a, const coverage::Pose2& b) {
    return StopTurnGoTime({{a.x_m, a.y_m}, {b.x_m, b.y_m}}, a.heading_rad, b.heading_rad, true,
                          s_.route_options);
  };
  return OrderCells(from, finish_, ways, hop, hop_bound);
}

std::vector<Stop> PassPlanner::StopsOf(const Tour& tour,
                                       const std::vector<coverage::Point2>& spins) const {
  // OrderCells sees a spin as one more place with ways, after the strips.
  const int strips = static_cast<int>(tour.order.size()) - static_cast<int>(spins.size());
  std::vector<Stop> stops;
  for (size_t i = 0; i < tour.order.size(); ++i) {
    if (tour.order[i] >= strips)
      stops.push_back({-1, 0, spins[tour.order[i] - strips]});
    else
      stops.push_back({tour.order[i], tour.way[i], {}});
  }
  return stops;
}

bool PassPlanner::Joins(const Lane& a, const Lane& b) {
  auto turn = [&](coverage::Point2 from, double from_heading, coverage::Point2 to,
                  double to_heading) {
    s_.progress.Poll();
    const double t =
        s_.times.Time({from.x_m, from.y_m, from_heading}, {to.x_m, to.y_m, to_heading}, true);
    return t <= 2.0 * StopTurnGoTime({from, to}, from_heading, to_heading, true, s_.route_options);
  };
  const double h = a.heading_rad();
  return turn(a.end, h, b.end, h + dynamics::kPi) && turn(a.start, h + dynamics::kPi, b.start, h);
}

Strips PassPlanner::StripsOf(const coverage::PassPlan& lanes_of,
                             const coverage::Region& link_region) {
  Strips st;
  // Lanes grouped by cell, in coverage's order inside a cell.
  std::vector<std::vector<Lane>> by_cell(lanes_of.decomposition.cells.size());
  for (const Lane& l : lanes_of.lanes)
    if (l.cell >= 0 && l.cell < static_cast<int>(by_cell.size())) by_cell[l.cell].push_back(l);
  std::vector<Lane> pass_lanes;
  for (const auto& cell_lanes : by_cell)
    pass_lanes.insert(pass_lanes.end(), cell_lanes.begin(), cell_lanes.end());
  const Joinable joinable = [&](const Lane& a, const Lane& b) { return Joins(a, b); };
  for (const std::vector<Lane>& strip :
       SplitIntoStrips(pass_lanes, lanes_of.sweep_angle_rad, s_.lane_spacing, joinable)) {
    const int c = strip.front().cell;
    // A strip on another piece of the admissible centres is driven when the machine is there.
    if (s_.piece_count > 1 && !WithinRegion({scope_.piece}, strip.front().start, kStrayTolerance_m))
      continue;
    auto cell_ways = WaysOf(strip, link_region);
    const coverage::Pose2& from = here_;
    const coverage::Pose2 to{cell_ways[0].lanes.front().start.x_m,
                             cell_ways[0].lanes.front().start.y_m, 0.0};
    // The cheap query first; the full one only to say why a cell cannot be reached.
    const Route probe =
        s_.times.Time(from, to, false) == kInf ? s_.router.Plan(from, to, false) : Route{};
    if (!probe.message.empty() && !probe.found) {
      // Once per cell, naming the first of its strips that cannot be reached.
      const bool said = std::any_of(st.issues.begin(), st.issues.end(),
                                    [&](const PlanIssue& issue) { return issue.cell == c; });
      if (!said)
        st.issues.push_back(
            {k_, c,
             CellName(k_, c) + " cannot be reached from the machine's position: " + probe.message});
      continue;
    }
    CellWays tw;
    for (const CellWay& w : cell_ways) {
      tw.entry.push_back(EntryOf(w));
      tw.exit.push_back(ExitOf(w));
    }
    st.cell_ids.push_back(c);
    st.ways.push_back(std::move(cell_ways));
    st.tour_ways.push_back(std::move(tw));
  }
  return st;
}

Drive PassPlanner::DriveTour(const std::vector<Stop>& stops, const Strips& strips, bool uturns) {
  Drive d;
  for (size_t i = 0; i < stops.size() && ex_.time_s() < losing_after_s_; ++i) {
    // A stop with no room for a move it needs (without turns in place: a bay too small for a
    // three-point turn) is left out, and said; it never cancels the pass.
    const Executor::Mark at_stop = ex_.mark();
    const Drive before_stop = d;
    if (Moved stop = DriveStop(stops, i, strips, uturns, d); !stop) {
      ex_.Rollback(at_stop);
      d = before_stop;
      const int cell = stops[i].strip < 0 ? -1 : strips.cell_ids[stops[i].strip];
      d.issues.push_back(
          {k_, cell,
           (cell < 0 ? "pass " + std::to_string(k_ + 1) + " patch" : CellName(k_, cell)) +
               " is left out: " + stop.why()});
    }
  }
  return d;
}

Moved PassPlanner::DriveStop(const std::vector<Stop>& stops, size_t i, const Strips& strips,
                             bool uturns, Drive& d) {
  s_.progress.Report(s_.PassProgress(scope_.piece_index, k_, 0.9 * i / stops.size()),
                     s_.PassStage(k_));
  const int k = k_;
  const double lane_speed = s_.lane_speed;
  const Stop& stop = stops[i];
  if (stop.strip < 0) {
    const coverage::Point2 target = stop.spin_at;
    const Route to = RouteFrom(ex_, s_, {target.x_m, target.y_m, 0.0}, false);
    if (!to.found) return {};
    if (Moved m = Follow(ex_, s_, to, SegmentRole::kTransit, k, s_.v_max); !m) return m;
    return ex_.RotateBy(2.0 * dynamics::kPi, SegmentRole::kTurn, k);
  }
  const CellWay& way = strips.ways[stop.strip][stop.way];
  const int cell = strips.cell_ids[stop.strip];
  const Lane& first = way.lanes.front();
  const Route in =
      RouteFrom(ex_, s_, {first.start.x_m, first.start.y_m, first.heading_rad()}, true);
  if (!in.found) {
    d.issues.push_back(
        {k, cell, CellName(k, cell) + ": no route to its first lane: " + in.message});
    return {};
  }
  if (Moved m = Follow(ex_, s_, in, SegmentRole::kTransit, k, s_.v_max); !m) return m;
  bool moving = false;  // entering lane j at speed, out of a U-turn
  for (size_t j = 0; j < way.lanes.size(); ++j) {
    const Lane& lane = way.lanes[j];
    s_.progress.Poll();
    // What is left of the lane, along it from where the machine is.
    const double h = lane.heading_rad(), c = std::cos(h), sn = std::sin(h);
    const double left_m = uturns ? std::max(0.0, (lane.end.x_m - ex_.state().x_m) * c +
                                                     (lane.end.y_m - ex_.state().y_m) * sn)
                                 : lane.length_m();
    const SegmentRole onto = j == 0 ? SegmentRole::kTransit : SegmentRole::kTurn;
    ++d.lanes;
    if (uturns && j + 1 < way.lanes.size()) {
      const Lane& next = way.lanes[j + 1];
      // Run on to whichever lane end reaches further, brake for the U-turn's first phase and
      // turn; or, if that does not work out, stop at the lane end and turn in place.
      const double further_m =
          std::max(0.0, (next.start.x_m - lane.end.x_m) * c + (next.start.y_m - lane.end.y_m) * sn);
      const Executor::Mark before_lane = ex_.mark();
      if (!moving) {
        if (Moved m = ex_.RotateTo(h, onto, k); !m) return m;
      }
      const double brake_m = ex_.UTurnBrakeDistance(lane_speed);
      if (left_m + further_m > brake_m + kUTurnEarly_m + 1.0) {
        const Moved run = LaneRun(lane, left_m + further_m - brake_m - kUTurnEarly_m, false);
        if (!run && !flow_) return run;
        // (A U-turn refused for want of room lays nothing; one whose samples stray is taken
        // back with the lane, which then ends in a turn in place.)
        // (In the flow layout, onto a line aside of the next lane where a small hole lies too
        // near its start to swerve round.)
        const double aside = EntryAside(next);
        const double nh = next.heading_rad();
        if (run && ex_.UTurn({next.start.x_m - aside * std::sin(nh),
                              next.start.y_m + aside * std::cos(nh)},
                             nh, lane_speed, s_.inside, SegmentRole::kTurn, k)) {
          aside_m_ = aside;
          ++d.turns;
          moving = true;
          continue;
        }
      }
      ex_.Rollback(before_lane);
    }
    const Executor::Mark before_run = ex_.mark();
    Moved run = moving ? LaneRun(lane, left_m, true) : ex_.RotateTo(h, onto, k);
    if (run && !moving)
      run = flow_ ? LaneRun(lane, left_m, true)
                  : ex_.Advance(left_m, lane_speed, SegmentRole::kLane, k);
    // In the flow layout a lane that finds no way past an obstacle is left to the mop-up, not
    // its strip: the machine stops where the lane begins and goes on to the next lane.
    const bool skipped = !run;
    if (skipped) {
      if (!flow_) return run;
      ex_.Rollback(before_run);
      if (Moved m = ex_.CruiseToStop(0.0, h, lane_speed, SegmentRole::kLane, k); !m) return m;
    }
    moving = false;
    if (j + 1 == way.lanes.size()) break;
    ++d.turns;
    const Lane& next = way.lanes[j + 1];
    if (way.link_after[j] && !skipped) {
      if (Moved m = ex_.MoveTo({next.start.x_m, next.start.y_m}, lane_speed, SegmentRole::kTurn, k);
          !m)
        return m;
    } else {
      const Route turn =
          RouteFrom(ex_, s_, {next.start.x_m, next.start.y_m, next.heading_rad()}, true);
      if (!turn.found) {
        d.issues.push_back({k, cell,
                            CellName(k, cell) + ": no way from lane " + std::to_string(j) +
                                " to the next: " + turn.message});
        break;
      }
      if (Moved m = Follow(ex_, s_, turn, SegmentRole::kTurn, k, lane_speed); !m) return m;
    }
  }
  return {};
}

void PassPlanner::StartOver() {
  ex_ = before_pass_;
  pass_coverage_ = scope_.blank;
  fed_ = pass_first_sample_;
}

std::vector<coverage::Point2> PassPlanner::PatchesLeft(
    double* ratio, std::vector<coverage::PolygonWithHoles>* polygons) {
  s_.progress.Poll();
  const dynamics::State& pass_start = before_pass_.state();
  std::vector<coverage::TimedPose> poses;
  if (fed_ == pass_first_sample_)
    poses.push_back({0.0, pass_start.x_m, pass_start.y_m, pass_start.heading_rad, k_});
  for (; fed_ < ex_.samples().size(); ++fed_) {
    const dynamics::State& q = ex_.samples()[fed_].state;
    poses.push_back({ex_.samples()[fed_].t_s, q.x_m, q.y_m, q.heading_rad, k_});
  }
  pass_coverage_.Extend(poses);
  s_.progress.Poll();
  const coverage::CoverageReport pass_cover = pass_coverage_.Report();
  s_.progress.Poll();
  std::vector<coverage::Point2> targets;
  const double smallest =
      pass_cover.coverage_ratio < kMopUpTargetRatio ? kMopUpNoise_m2 : kMopUpPatch_m2;
  for (const coverage::PolygonWithHoles& patch : pass_cover.uncovered) {
    const double area = coverage::Area(patch);
    if (area < smallest) continue;
    if (polygons) polygons->push_back(patch);
    coverage::Point2 centre{0, 0};
    for (const auto& q : patch.outer.points) centre = {centre.x_m + q.x_m, centre.y_m + q.y_m};
    const double n = static_cast<double>(patch.outer.points.size());
    targets.push_back(NearestAdmissible(s_.admissible, {centre.x_m / n, centre.y_m / n}));
    // A patch larger than a full turn finishes (a bay no lane of the pass runs into) gets a
    // target every reach across it too, each at the admissible centre nearest to it.
    if (area > kMopUpOneTurn_m2) {
      double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
      for (const auto& q : patch.outer.points) {
        x0 = std::min(x0, q.x_m), x1 = std::max(x1, q.x_m);
        y0 = std::min(y0, q.y_m), y1 = std::max(y1, q.y_m);
      }
      const double step = s_.footprint.reach_m();
      for (double x = x0 + 0.5 * step; x < x1; x += step)
        for (double y = y0 + 0.5 * step; y < y1; y += step)
          if (coverage::Contains(coverage::Region{patch}, {x, y}))
            targets.push_back(NearestAdmissible(s_.admissible, {x, y}));
    }
  }
  *ratio = pass_cover.coverage_ratio;
  return targets;
}

double PassPlanner::MopUp(const std::vector<coverage::Point2>* known, double known_ratio) {
  double ratio = known_ratio;
  for (int round = 0;; ++round) {
    std::vector<coverage::Point2> targets = round == 0 && known ? *known : PatchesLeft(&ratio);
    // Resuming a run, specks below kMopUpNoise_m2 strewn by the tracking noise of the logged
    // sweep can hold the raster short of kMopUpTargetRatio with nothing left for a mop-up to go
    // for: the pass is then as finished as the planner can make it (the check judges it).
    if (targets.empty() && scope_.left_before) ratio = std::max(ratio, kMopUpTargetRatio);
    if (targets.empty() || round == 2) break;
    std::vector<coverage::Point2> visited;
    if (flow_) targets = MopUpTour(targets, {ex_.state().x_m, ex_.state().y_m});
    while (!targets.empty() && ex_.time_s() < losing_after_s_) {
      // Greedy: nearest patch first; a full turn finishes everything within the reach. (Or in
      // the order of the tour, where one was made.)
      const dynamics::State& at = ex_.state();
      size_t best = 0;
      for (size_t t = 1; t < targets.size() && !flow_; ++t)
        if (std::hypot(targets[t].x_m - at.x_m, targets[t].y_m - at.y_m) <
            std::hypot(targets[best].x_m - at.x_m, targets[best].y_m - at.y_m))
          best = t;
      s_.progress.Poll();
      const coverage::Point2 target = targets[best];
      targets.erase(targets.begin() + static_cast<long>(best));
      bool near_visited = false;
      for (const auto& v : visited)
        near_visited |=
            std::hypot(v.x_m - target.x_m, v.y_m - target.y_m) < 0.5 * s_.footprint.reach_m();
      if (near_visited) continue;
      const Route to = RouteFrom(ex_, s_, {target.x_m, target.y_m, 0.0}, false);
      if (!to.found) continue;
      const Executor::Mark before_spin = ex_.mark();
      if (!Follow(ex_, s_, to, SegmentRole::kTransit, k_, s_.v_max) ||
          !ex_.RotateBy(2.0 * dynamics::kPi, SegmentRole::kTurn, k_)) {
        ex_.Rollback(before_spin);  // no room to turn there without turning in place
        continue;
      }
      visited.push_back(target);
    }
  }
  return ratio;
}

// Shuttling along a corridor: where the admissible centres are too narrow for a three-point
// turn (at most 1.5 m across its longest edge) and the machine faces along it, the pass drives
// two lines kEdgeInsetThreePoint_m inside its long sides from end to end, forward one way and
// backing the other, and steps sideways (Executor::Sidestep) from one line to the other.
bool PassPlanner::Shuttle() {
  const std::optional<Corridor> corridor = CorridorOf(coverage::Region{scope_.piece});
  if (!corridor) return false;
  const Corridor& c = *corridor;
  const double facing = coverage::WrapAngle(ex_.state().heading_rad - std::atan2(c.uy, c.ux));
  if (!(std::fabs(facing) < 1e-3 || std::fabs(std::fabs(facing) - dynamics::kPi) < 1e-3))
    return false;
  const double dir = std::fabs(facing) < 0.5 * dynamics::kPi ? 1.0 : -1.0;
  auto s_of = [&](double x, double y) { return (x - c.o.x_m) * c.ux + (y - c.o.y_m) * c.uy; };
  auto t_of = [&](double x, double y) { return (x - c.o.x_m) * -c.uy + (y - c.o.y_m) * c.ux; };
  // The nearer side first.
  const double t0 = t_of(ex_.state().x_m, ex_.state().y_m);
  const bool high_first = std::fabs(c.sides[1].t - t0) < std::fabs(c.sides[0].t - t0);
  const Corridor::Side& first = c.sides[high_first ? 1 : 0];
  const Corridor::Side& second = c.sides[high_first ? 0 : 1];
  const double t_first = first.t, t_second = second.t;
  const double lo1 = first.lo, hi1 = first.hi, lo2 = second.lo, hi2 = second.hi;
  const double step_room = 1.6;  // a sidestep across the corridor runs about 1.4 m on
  auto here_s = [&]() { return s_of(ex_.state().x_m, ex_.state().y_m); };
  auto here_t = [&]() { return t_of(ex_.state().x_m, ex_.state().y_m); };
  // Straight along the line to s (ahead: forward, behind: backing up).
  auto drive_to = [&](double s_target, SegmentRole role) {
    const double ahead = dir * (s_target - here_s());
    return ahead > 0 ? ex_.Advance(ahead, s_.lane_speed, role, k_) : ex_.Back(-ahead, role, k_);
  };
  const double ahead_end1 = dir > 0 ? hi1 : lo1, behind_end1 = dir > 0 ? lo1 : hi1;
  const double ahead_end2 = dir > 0 ? hi2 : lo2, behind_end2 = dir > 0 ? lo2 : hi2;
  // Onto the first line, with room ahead for the sidestep.
  if (dir * (ahead_end1 - here_s()) < step_room &&
      !drive_to(ahead_end1 - dir * step_room, SegmentRole::kTransit))
    return false;
  return ex_.Sidestep(dir * (t_first - here_t()), s_.inside, SegmentRole::kTransit, k_) &&
         drive_to(behind_end1, SegmentRole::kLane) && drive_to(ahead_end1, SegmentRole::kLane) &&
         drive_to(ahead_end1 - dir * step_room, SegmentRole::kTurn) &&
         ex_.Sidestep(dir * (t_second - here_t()), s_.inside, SegmentRole::kTurn, k_) &&
         drive_to(ahead_end2, SegmentRole::kLane) && drive_to(behind_end2, SegmentRole::kLane);
}

}  // namespace trowel::planner::internal
