// `trowel resume`: the rest of an interrupted plan, from what the machine actually did.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>

#include "planner/plan.h"
#include "planner/resume.h"
#include "server/commands.h"
#include "server/inputs.h"
#include "server/output.h"
#include "server/plan_io.h"
#include "server/rest_inputs.h"

namespace trowel::cli {
namespace {

struct ResumeArgs {
  std::string site_path, plan_path, log_path, machine_path, done_path;
  std::optional<double> lane_speed_mps, min_coverage, clearance_m;
  bool no_rotation_in_place = false;
  std::string out_json, out_svg;
  ImportFlags source;
};

int RunResume(const ResumeArgs& a) {
  CheckWritable({a.out_json, a.out_svg});
  const coverage::Site site = LoadSiteSource(a.site_path, a.source.Options()).site;
  const InterruptedRun run =
      ReadInterruptedPlan(Ungzipped(ReadTextFile(a.plan_path), a.plan_path), a.plan_path);
  // The interrupted plan's options, but those given here.
  planner::PlanOptions options = run.options;
  if (a.lane_speed_mps) options.lane_speed_mps = a.lane_speed_mps;
  if (a.min_coverage) options.min_coverage = *a.min_coverage;
  if (a.clearance_m) options.clearance_m = *a.clearance_m;
  if (a.no_rotation_in_place) options.rotation_in_place = false;
  CheckPlanOptions(options, Naming::kFlag);
  const dynamics::Machine machine =
      a.machine_path.empty() ? run.machine : LoadMachine(a.machine_path);
  CheckLaneSpeed(options, machine, Naming::kFlag);
  std::vector<coverage::PolygonWithHoles> done;
  if (!a.done_path.empty()) done = ReadDonePolygons(ReadTextFile(a.done_path), a.done_path, site);
  planner::LogReading reading;
  const planner::Resumption resume =
      ReadResumption(ReadTextFile(a.log_path), a.log_path, run, site, std::move(done), &reading);

  planner::Plan plan;
  try {
    ProgressBar bar;
    plan =
        planner::PlanRest(site, machine, options, resume,
                          [&](double f, const std::string& stage) { return bar.Update(f, stage); });
  } catch (const std::invalid_argument& e) {
    // Options and machine are checked above: what is refused now is where the machine stands
    // (named by the log's last row) or the site.
    throw CommandError(a.log_path + ": " + e.what());
  }
  const std::string json = PlanToJson(plan);
  std::vector<PendingFile> files = {{a.out_json, EndsWithGz(a.out_json) ? Gzipped(json) : json}};
  if (!a.out_svg.empty()) files.push_back({a.out_svg, PlanSvg(plan, site)});
  CommitAll(files);

  const planner::PlanMetrics& m = plan.metrics;
  std::printf(
      "log %s: %d rows, %d tracking glitches dropped, %d gaps, median residual %.4f m; the machine "
      "stands at (%.3f, %.3f) heading %.1f deg, on pass %d at t = %.1f s of %.1f s\n",
      a.log_path.c_str(), reading.rows, reading.glitches, reading.gaps, reading.residual_m,
      resume.start.x_m, resume.start.y_m,
      std::remainder(resume.start.heading_rad, 2.0 * dynamics::kPi) * 180.0 / dynamics::kPi,
      resume.first_pass + 1, resume.resumed_at_s, run.plan.end_s);
  // A log that is not of this plan strays from it throughout, not only where it was pushed.
  if (reading.median_off_plan_m > 0.5)
    std::printf(
        "note: the log lies a median %.2f m from the plan's path at the same times: is it "
        "the run of this plan?\n",
        reading.median_off_plan_m);
  std::printf(
      "rest of %s: %d lanes, %d turns, %zu segments; duration %.1f s (the plan had %.1f s "
      "left)\n",
      site.name.empty() ? a.site_path.c_str() : site.name.c_str(), m.lane_count, m.turn_count,
      plan.segments.size(), m.duration_s,
      std::max(0.0, run.plan.end_s - resume.resumed_at_s) + 0.0);
  for (const auto& p : m.passes)
    std::printf(
        "pass %d: covered before %.1f m2, by the rest %.1f m2, together %.1f of %.1f m2 "
        "(%.2f %%)\n",
        p.pass + 1, p.covered_before_m2, p.covered_by_rest_m2, p.covered_area_m2,
        m.reachable_area_m2, 100.0 * p.coverage_ratio);
  std::printf("planning took %.3f s\n", m.planning_time_s);
  for (const auto& issue : plan.issues) {
    const bool finished = issue.pass >= 0 && issue.pass < static_cast<int>(m.passes.size()) &&
                          m.passes[issue.pass].coverage_ratio >= options.min_coverage;
    std::printf("%s: %s\n", finished ? "note" : "not covered", issue.message.c_str());
  }
  std::printf("rest %s\n", plan.status_message.c_str());
  return plan.status == planner::PlanStatus::kComplete ? 0 : kPlanIncomplete;
}

}  // namespace

void AddResumeCommand(CLI::App& app) {
  auto args = std::make_shared<ResumeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "resume", "Plan the rest of an interrupted plan from the executed run's log");
  cmd->add_option("site", args->site_path, "Site GeoJSON, or the CAD or GIS file it came from")
      ->required();
  cmd->add_option("plan", args->plan_path, "The interrupted plan JSON")->required();
  cmd->add_option("log", args->log_path,
                  "The executed run: a calibration-log CSV on the plan's clock, optionally with "
                  "a 0-based `pass` column")
      ->required();
  cmd->add_option("--machine", args->machine_path, "Machine profile JSON (default: the plan's)");
  cmd->add_option("--done", args->done_path,
                  "GeoJSON polygons finished by other means (hand, edger), site frame");
  cmd->add_option("--lane-speed-mps", args->lane_speed_mps,
                  "Cruise speed on lanes (default: the plan's)");
  cmd->add_flag("--no-rotation-in-place", args->no_rotation_in_place,
                "Never turn on the spot in the rest (default: as the plan)");
  cmd->add_option("--clearance-m", args->clearance_m, "Planned clearance (default: the plan's)");
  cmd->add_option("--min-coverage", args->min_coverage,
                  "Fraction of the reachable region each pass must cover with what was done "
                  "before (default: the plan's)");
  cmd->add_option("-o,--output", args->out_json,
                  "Output plan JSON of the rest (gzip'd where the name ends in .gz)")
      ->required();
  cmd->add_option("--svg", args->out_svg, "Output picture of the rest");
  AddImportFlags(cmd, &args->source);
  cmd->callback([args] {
    const int status = RunResume(*args);
    if (status != 0) throw CheckFailed(status);
  });
}

}  // namespace trowel::cli
