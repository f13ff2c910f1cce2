// Reading an executed run's log into what PlanRest (plan.h) takes over from.
//
// The log is a calibration log (dynamics/calibration_log.h) on the interrupted plan's clock,
// with an optional integer column `pass` (0-based); a row without it takes the pass of the
// plan's segment in force at its time (docs/formats.md, "Resume log"). The poses are measured,
// so they carry tracking noise and the odd outlier; they are cleaned as follows before anything
// is counted as swept:
//  - outliers: a row is a glitch where its position (or heading) is far both from where the
//    rows before it and from where the rows after it put the machine (constant velocity through
//    the two neighbours on each side), farther than kOutlierFloor_m (0.05 m, 0.2 rad) or eight
//    times the log's median residual, whichever is more. A glitch is dropped: the calibration's
//    robust loss likewise leaves out what lies far from its neighbours. A machine pushed aside
//    moves smoothly, and a step to a new pose that holds there is no glitch (the rows after it
//    agree with it); only the very last row, which has no rows after it, is judged on the rows
//    before alone.
//  - gaps: between two kept rows more than kGap_s apart, or farther apart than the machine can
//    drive in the time, nothing is counted as swept.
//  - refused, naming the line: a kept pose off the slab (outside the pour, in a blockout, or in
//    an obstacle), a time before 0 or beyond the plan's end, a pass that is not one of the
//    plan's, and every bad row the calibration reader refuses.
// The machine is taken to stand, at rest, at the last kept pose.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "coverage/site.h"
#include "dynamics/calibration_log.h"
#include "dynamics/machine.h"
#include "planner/plan.h"

namespace trowel::planner {

// A resume log as read: the calibration reader's samples, and each one's `pass` column where the
// log has one.
struct ResumeLog {
  dynamics::CalibrationRun run;
  std::vector<std::optional<int>> pass;  // one per sample of `run`
};

// Parses a resume log. On bad input returns nullopt and writes one line to *error, naming the
// source and the line: the calibration reader's messages, and "<source> line 5, column pass:
// '1.5' is not a whole number".
std::optional<ResumeLog> ParseResumeLog(const std::string& text, const std::string& source,
                                        std::string* error);

// What the interrupted plan says, as the reading of its log needs it.
struct InterruptedPlan {
  int passes = 1;
  std::vector<PlanSegment> segments;  // for the pass in force at a row's time
  double end_s = 0.0;                 // when its last command ends
  // The state each segment starts in (the plan's sample at its start), for continuing it
  // (Resumption::continuation); empty: not known.
  std::vector<dynamics::State> segment_starts;
  // Its samples, to say how far the log strays from them (LogReading::median_off_plan_m);
  // empty: not known.
  std::vector<dynamics::Sample> samples;
  // The coverage ratio it states for each pass (Resumption::plan_pass_ratios); empty: not known.
  std::vector<double> pass_ratios;
};

// The state each segment starts in: the plan's sample at its start (a plan has one at every
// segment boundary). Empty where a boundary has no sample.
std::vector<dynamics::State> SegmentStartStates(const std::vector<PlanSegment>& segments,
                                                const std::vector<dynamics::Sample>& samples);

// How the log was read, for the user.
struct LogReading {
  int rows = 0;
  int glitches = 0;         // outliers dropped
  int gaps = 0;             // places where nothing was counted as swept
  double residual_m = 0.0;  // the median residual of the positions (about the noise level)
  // The median distance of the kept poses from the plan's samples at the same times (−1: not
  // known). A machine pushed aside strays at the end; a log of another plan strays throughout.
  double median_off_plan_m = -1.0;
};

// The resumption a log gives: the kept poses with their passes, the last one where the machine
// stands (and its pass the first of the rest), and `done` as finished in every pass.
// @throws std::invalid_argument with one line naming the source and the line.
Resumption ResumptionFromLog(const ResumeLog& log, const InterruptedPlan& plan,
                             const coverage::Site& site, const dynamics::Machine& machine,
                             std::vector<coverage::PolygonWithHoles> done, LogReading* reading);

}  // namespace trowel::planner
