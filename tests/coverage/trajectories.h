// Trajectories for coverage verification tests and benchmarks: a machine driving lanes.
#pragma once

#include <cmath>
#include <vector>

#include "coverage/geometry.h"
#include "coverage/lanes.h"
#include "coverage/verification.h"

namespace trowel::coverage::testing {

// Drives the lanes in order at `speed_mps`, sampling every `period_s`, heading along each lane;
// between consecutive lanes it turns in place toward the next lane's start (`turn_step_rad` per
// sample), drives there and turns onto the lane, as a boustrophedon turn does.
inline std::vector<TimedPose> DriveLanes(const std::vector<Lane>& lanes, double speed_mps,
                                         double period_s, double turn_step_rad) {
  std::vector<TimedPose> poses;
  double t = 0.0;
  auto add = [&](Point2 p, double heading, int pass) {
    poses.push_back({t, p.x_m, p.y_m, heading, pass});
    t += period_s;
  };
  auto turn = [&](Point2 at, double from, double to, int pass) {
    const double delta = WrapAngle(to - from);
    const int steps = static_cast<int>(std::ceil(std::fabs(delta) / turn_step_rad));
    for (int k = 1; k <= steps; ++k) add(at, from + delta * k / steps, pass);
  };
  auto drive = [&](Point2 a, Point2 b, double heading, int pass) {
    const double length = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    const int steps = std::max(1, static_cast<int>(std::ceil(length / (speed_mps * period_s))));
    for (int k = 1; k <= steps; ++k)
      add({a.x_m + (b.x_m - a.x_m) * k / steps, a.y_m + (b.y_m - a.y_m) * k / steps}, heading,
          pass);
  };
  for (size_t i = 0; i < lanes.size(); ++i) {
    const Lane& lane = lanes[i];
    const double h = lane.heading_rad();
    if (i == 0) add(lane.start, h, lane.pass);
    drive(lane.start, lane.end, h, lane.pass);
    if (i + 1 < lanes.size()) {
      const Lane& next = lanes[i + 1];
      const double to_next =
          std::atan2(next.start.y_m - lane.end.y_m, next.start.x_m - lane.end.x_m);
      turn(lane.end, h, to_next, lane.pass);
      drive(lane.end, next.start, to_next, next.pass);
      turn(next.start, to_next, next.heading_rad(), next.pass);
    } else {
      turn(lane.end, h, h + M_PI, lane.pass);  // a last turn in place, as at every lane end
    }
  }
  return poses;
}

}  // namespace trowel::coverage::testing
