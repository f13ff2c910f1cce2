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
  // left the pass short (what no layout reaches), the continued layout finishes the pass when it
  // covers what that plan said (to 0.3 %: the raster reads up to 0.2 % below the exact
  // measure), and is kept where it is the faster.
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
  // shuttle does not apply: a pass is never dropped for what it could not do. Resuming, the
  // shuttle of what is left is kept where it is Better than the continued layout.
  const bool no_lanes = !kept || kept->drive.lanes == 0;
  if (!s_.options.rotation_in_place) {
    std::optional<PassCandidate> shuttled = Shuttled();
    const bool shuttles = shuttled.has_value();
    if (shuttles && (no_lanes || Better(*shuttled, *kept))) {
      // What a shuttled pass cannot finish (the scallops between the discs at the corridor's
      // ends, which need the machine square to them); the shortfall itself is reported at the
      // end.
      if (shuttled->ratio < s_.options.min_coverage)
        out.short_why =
            "the rest (at a corridor's ends, which need the machine square to them) cannot be "
            "reached without turning in place, and is left for the edger";
      kept = std::move(shuttled);
    } else if (!shuttles && no_lanes) {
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
  // Driven into the ends first, the lines 1 mm and then 5 mm in from the sides; else as the
  // corridor's lines run (not shuttled either where a move of the shuttle leaves the corridor).
  bool shuttled = false;
  for (const auto& [into_the_ends, side_inset_m] :
       {std::pair{true, kShuttleSideInset_m}, std::pair{true, kEdgeInsetThreePoint_m},
        std::pair{false, kEdgeInsetThreePoint_m}}) {
    StartOver();
    if ((shuttled = Shuttle(into_the_ends, side_inset_m))) break;
  }
  if (!shuttled) return std::nullopt;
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
// turn (at most 1.5 m across its longest edge) and the machine faces along it (to
// kShuttleSquareUp_rad: it squares up first), the pass drives two lines just inside its long sides,
// forward one way and backing the other, and steps sideways (Executor::Sidestep) from one line to
// the other. Each line is driven over the stretch where its half of the corridor has something left
// (a pass from its start: end to end; a rest: what the log left), with kShuttlePad_m more at each
// end. The admissible centres stop L + R2 (and the clearance) short of the slab's end, where the
// machine could turn; facing along the corridor its discs need only R2 there, so each line runs
// on into the end as far as both discs keep the clearance (less kShuttleEndRoom_m): on the narrow
// strip that is 0.43 m further at each end, where stopping at the corridor's ends would leave
// 1.0 m2 at each. The sidesteps stay where the corridor's own ends leave them room.
bool PassPlanner::Shuttle(bool into_the_ends, double side_inset_m) {
  const std::optional<Corridor> corridor = CorridorOf(coverage::Region{scope_.piece});
  if (!corridor) return false;
  const Corridor& c = *corridor;
  const double heading = std::atan2(c.uy, c.ux);
  const double facing = coverage::WrapAngle(ex_.state().heading_rad - heading);
  auto square = [](double f) { return std::min(std::fabs(f), dynamics::kPi - std::fabs(f)); };
  // (A rest starts where the log left the machine: a little askew, or turned by a push. It is
  // squared up below, once the lines are known.)
  if (square(facing) > kShuttleSquareUp_rad) return false;
  const double dir = std::fabs(facing) < 0.5 * dynamics::kPi ? 1.0 : -1.0;
  auto s_of = [&](double x, double y) { return (x - c.o.x_m) * c.ux + (y - c.o.y_m) * c.uy; };
  auto t_of = [&](double x, double y) { return (x - c.o.x_m) * -c.uy + (y - c.o.y_m) * c.ux; };
  // The nearer side first.
  const double t0 = t_of(ex_.state().x_m, ex_.state().y_m);
  const bool high_first = std::fabs(c.sides[1].t - t0) < std::fabs(c.sides[0].t - t0);
  const Corridor::Side& first = c.sides[high_first ? 1 : 0];
  const Corridor::Side& second = c.sides[high_first ? 0 : 1];
  // The corridor's lines are kEdgeInsetThreePoint_m in from its sides: moved out to
  // side_inset_m (sides[0] is the lower in t).
  const double outwards = kEdgeInsetThreePoint_m - side_inset_m;
  const double t_first = first.t + (high_first ? outwards : -outwards);
  const double t_second = second.t + (high_first ? -outwards : outwards);
  // How far on from s along the line at t (towards sign) the machine fits facing along it, in
  // 1 cm steps up to its reach, less kShuttleEndRoom_m.
  auto end_from = [&](double t, double s, double sign) {
    if (!into_the_ends) return s;
    dynamics::State q;
    q.heading_rad = heading;
    double on = 0.0;
    for (double next = 0.01; next <= s_.footprint.reach_m(); next += 0.01) {
      const double at = s + sign * next;
      q.x_m = c.o.x_m + at * c.ux - t * c.uy;
      q.y_m = c.o.y_m + at * c.uy + t * c.ux;
      if (!s_.fits(q)) break;
      on = next;
    }
    return s + sign * std::max(0.0, on - kShuttleEndRoom_m);
  };
  // In the way the machine faces (f = dir s): each line's ends, and the stretch of it to drive.
  struct Line {
    double t, lo, hi;                // its ends, in f
    double in_lo, in_hi;             // where it is on the admissible centres, in f
    double from = kInf, to = -kInf;  // what to drive, in f; none where from > to
  };
  auto line_of = [&](double t, const Corridor::Side& side) {
    const double a = end_from(t, side.lo, -1.0), b = end_from(t, side.hi, 1.0);
    return Line{t, std::min(dir * a, dir * b), std::max(dir * a, dir * b),
                std::min(dir * side.lo, dir * side.hi), std::max(dir * side.lo, dir * side.hi)};
  };
  Line lines[2] = {line_of(t_first, first), line_of(t_second, second)};
  // Each half of the corridor is finished by the line on its side: the stretch of it with
  // patches left (their outlines' corners), padded and within the line's ends. A patch whose
  // centre lies past a line's end counts only where it is larger than kMopUpPatch_m2: an end left
  // undriven (0.56 m2 a half on the reference machine), not the scallops between the discs there
  // (0.05-0.1 m2), which driving into the end again does not reach, and which would call for the
  // whole corridor to be driven again.
  double ratio = 0.0;
  std::vector<coverage::PolygonWithHoles> left;
  PatchesLeft(&ratio, &left);
  const double t_mid = 0.5 * (t_first + t_second);
  auto half_of = [&](double t) { return (t - t_mid) * (t_first - t_mid) > 0.0 ? 0 : 1; };
  for (const coverage::PolygonWithHoles& patch : left) {
    if (MeanWidth_m(patch) <= kThinPatch_m) continue;  // (a logged sweep's frayed edge)
    coverage::Point2 centre{0.0, 0.0};
    for (const coverage::Point2& q : patch.outer.points)
      centre = {centre.x_m + q.x_m, centre.y_m + q.y_m};
    const double n = static_cast<double>(patch.outer.points.size());
    const double fc = dir * s_of(centre.x_m / n, centre.y_m / n);
    const double tc = t_of(centre.x_m / n, centre.y_m / n);
    Line& line = lines[half_of(tc)];
    if (fc < line.lo || fc > line.hi) {
      if (coverage::Area(patch) <= kMopUpPatch_m2) continue;
      const double end = fc < line.lo ? line.lo : line.hi;
      line.from = std::min(line.from, end - kShuttlePad_m);
      line.to = std::max(line.to, end + kShuttlePad_m);
      continue;
    }
    for (const coverage::Point2& q : patch.outer.points) {
      Line& on = lines[half_of(t_of(q.x_m, q.y_m))];
      const double f = dir * s_of(q.x_m, q.y_m);
      on.from = std::min(on.from, f - kShuttlePad_m);
      on.to = std::max(on.to, f + kShuttlePad_m);
    }
  }
  for (Line& line : lines) {
    line.from = std::max(line.from, line.lo);
    line.to = std::min(line.to, line.hi);
  }
  // A sidestep runs about 1.4 m on, turning: it starts on the corridor's own stretch (not in its
  // ends, where the machine fits only facing along it), at least this far short of its end ahead.
  const double step_room = 1.6;
  const double step_from = std::max(lines[0].in_lo, lines[1].in_lo);
  const double step_by = std::min(lines[0].in_hi, lines[1].in_hi) - step_room;
  auto here_f = [&]() { return dir * s_of(ex_.state().x_m, ex_.state().y_m); };
  auto here_t = [&]() { return t_of(ex_.state().x_m, ex_.state().y_m); };
  // Straight along the line to f (ahead: forward, behind: backing up).
  auto drive_to = [&](double f_target, SegmentRole role) {
    const double ahead = f_target - here_f();
    if (std::fabs(ahead) < 1e-6) return Moved{};
    return ahead > 0 ? ex_.Advance(ahead, s_.lane_speed, role, k_) : ex_.Back(-ahead, role, k_);
  };
  // Onto a line: with room ahead for the sidestep, which keeps to the admissible centres. In a
  // rest, a machine standing less than kShuttleAside_m inside the line already (where the log
  // left it) drives on beside it: late in a pass the sidestep would take most of what is left,
  // and what driving beside leaves along the side is a strip as narrow. A pass from its start
  // sidesteps onto the line (at 4 mm inside it, the narrow strip's pass lost 0.17 %).
  // (Outside the line, it is still on the admissible centres: between the line and their edge.)
  auto beside = [&](double t) {
    const double inside_by = (here_t() - t) * (t_mid > t ? 1.0 : -1.0);
    return scope_.left_before && inside_by > -side_inset_m - 4e-4 && inside_by < kShuttleAside_m;
  };
  auto onto = [&](double t, SegmentRole role) {
    if (beside(t)) return true;
    if (here_f() > step_by && !drive_to(step_by, role)) return false;
    if (here_f() < step_from && !drive_to(step_from, role)) return false;
    // (Squared up again after a line driven aimed: a sidestep keeps the heading it starts with.)
    const double along = dir > 0 ? heading : heading + dynamics::kPi;
    if (std::fabs(coverage::WrapAngle(ex_.state().heading_rad - along)) > 1e-9 &&
        !ex_.RotateTo(along, role, k_))
      return false;
    // (To the confinement's tolerance: a rest's machine driving beside its line may run on the
    // admissible centres' very edge.)
    return static_cast<bool>(ex_.Sidestep(dir * (t - here_t()), s_.confined, role, k_));
  };
  // Squared up to the corridor exactly (a line driven 1e-3 rad askew drifts 2 cm in 20 m); in a
  // rest where the machine drives on beside its first line (onto, below) and through to one end,
  // aimed at that end on the line, so that what is left along the side is a sliver, half the
  // strip driving parallel would leave.
  double aim = 0.0;
  for (const Line& line : lines) {
    if (line.from > line.to) continue;
    const double here = here_f();
    if (beside(line.t) && !(here > line.from && here < line.to)) {
      const double f_off = (here <= line.from ? line.to : line.from) - here;
      aim = dir * std::atan2(line.t - here_t(), std::fabs(f_off)) * (f_off > 0 ? 1.0 : -1.0);
    }
    break;
  }
  if (square(facing) > 0.0 || aim != 0.0) {
    const double along = (dir > 0 ? heading : heading + dynamics::kPi) + aim;
    if (!ex_.RotateTo(along, SegmentRole::kTransit, k_) ||
        std::fabs(coverage::WrapAngle(ex_.state().heading_rad - along)) >= 1e-3)
      return false;
  }
  bool driven = true, any = false;
  // On the lines, into the ends: confined to where the machine fits facing as it does, until it
  // is back on the admissible centres.
  if (into_the_ends) ex_.Confine(s_.fits);
  for (int i = 0; i < 2 && driven; ++i) {
    const Line& line = lines[i];
    if (line.from > line.to) continue;
    driven = onto(line.t, any ? SegmentRole::kTurn : SegmentRole::kTransit);
    any = true;
    // Through the stretch: from within it, to its nearer end first (a pass's first line from
    // the end behind the machine, its second from the end by the sidestep).
    const double here = here_f();
    const bool near_end_first = here > line.from && here < line.to;
    const double first_end = near_end_first
                                 ? (here - line.from < line.to - here ? line.from : line.to)
                                 : (here <= line.from ? line.from : line.to);
    const double last_end = first_end == line.from ? line.to : line.from;
    driven = driven && (!near_end_first || drive_to(first_end, SegmentRole::kLane)) &&
             drive_to(last_end, SegmentRole::kLane);
  }
  // Back onto the admissible centres, where whatever comes next may turn.
  const Line& last = lines[1].from <= lines[1].to ? lines[1] : lines[0];
  if (driven && any && here_f() < last.in_lo)
    driven = static_cast<bool>(drive_to(last.in_lo, SegmentRole::kTransit));
  if (driven && any && here_f() > last.in_hi)
    driven = static_cast<bool>(drive_to(last.in_hi, SegmentRole::kTransit));
  ex_.Confine(s_.confined);
  return driven && any;
}

}  // namespace trowel::planner::internal
