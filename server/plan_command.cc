// `trowel plan` (site in, verified plan out) and `trowel check` (a plan judged without trust).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>

#include "planner/check.h"
#include "planner/plan.h"
#include "server/commands.h"
#include "server/inputs.h"
#include "server/output.h"
#include "server/plan_io.h"

namespace trowel::cli {
namespace {

struct PlanArgs {
  std::string site_path, machine_path;
  int passes = 2;
  double overlap = 0.5;
  std::optional<double> angle_deg;
  std::optional<double> lane_speed_mps;
  bool no_rotation_in_place = false;
  double min_coverage = 0.995;
  double clearance_m = 0.01;
  std::string out_json, out_svg, out_geojson, out_dxf;
  ImportFlags source;
};

// Plans and writes every requested file; returns 0 for a complete plan, kPlanIncomplete for an
// incomplete one (planner/plan.h, PlanStatus).
int RunPlan(const PlanArgs& a) {
  CheckAngleDeg(a.angle_deg, "--angle-deg");
  planner::PlanOptions options;
  options.passes = a.passes;
  options.overlap = a.overlap;
  if (a.angle_deg) options.sweep_angle_rad = *a.angle_deg * dynamics::kPi / 180.0;
  options.lane_speed_mps = a.lane_speed_mps;
  options.rotation_in_place = !a.no_rotation_in_place;
  options.min_coverage = a.min_coverage;
  options.clearance_m = a.clearance_m;
  // Before any input is read: a slip in the flags is named first.
  CheckPlanOptions(options, Naming::kFlag);
  const ImportOptions import_options = a.source.Options();
  CheckWritable({a.out_json, a.out_svg, a.out_geojson, a.out_dxf});
  const LoadedSite loaded = LoadSiteSource(a.site_path, import_options);
  const coverage::Site& site = loaded.site;
  if (!a.out_dxf.empty() && !loaded.frame)
    throw CommandError("--dxf " + a.out_dxf + ": " + a.site_path +
                       " has no frame of a drawing to write back to (import it from CAD or GIS)");
  if (!a.out_dxf.empty() && loaded.frame->geographic)
    throw CommandError("--dxf " + a.out_dxf + ": " + a.site_path +
                       " is in longitude/latitude, which has no drawing units: --dxf is for CAD "
                       "and projected sources (--geojson writes the path in lon/lat)");
  const dynamics::Machine machine = LoadMachine(a.machine_path);
  CheckLaneSpeed(options, machine, Naming::kFlag);
  planner::Plan plan;
  try {
    ProgressBar bar;
    plan = planner::PlanSite(site, machine, options, [&](double f, const std::string& stage) {
      return bar.Update(f, stage);
    });
  } catch (const std::invalid_argument& e) {
    // The options and the machine are checked above: what the planner refuses now is the site
    // (an entry where the machine does not fit, a slab it fits nowhere on), named in its file.
    throw CommandError(a.site_path + ": " + e.what());
  }
  const std::string json = PlanToJson(plan);
  std::vector<PendingFile> files = {{a.out_json, EndsWithGz(a.out_json) ? Gzipped(json) : json}};
  if (!a.out_svg.empty()) files.push_back({a.out_svg, PlanSvg(plan, site)});
  // The path goes back to the source's coordinates when the site came from one.
  if (!a.out_geojson.empty())
    files.push_back({a.out_geojson,
                     loaded.frame ? PlanGeoJsonInSource(plan, *loaded.frame) : PlanGeoJson(plan)});
  if (!a.out_dxf.empty()) files.push_back({a.out_dxf, PlanDxf(plan, *loaded.frame)});
  CommitAll(files);

  const planner::PlanMetrics& m = plan.metrics;
  std::printf("planned %s: %d passes, %d lanes, %d turns, %zu segments\n",
              site.name.empty() ? a.site_path.c_str() : site.name.c_str(), options.passes,
              m.lane_count, m.turn_count, plan.segments.size());
  std::printf("duration %.1f s = %.3f x ideal %.1f s (lower bound %.1f s); path %.1f m\n",
              m.duration_s, m.ideal_duration_s > 0 ? m.duration_s / m.ideal_duration_s : 0.0,
              m.ideal_duration_s, m.lower_bound_duration_s, m.path_length_m);
  std::printf("reachable %.1f of %.1f m2 (edge bands %.1f m2); coverage %.2f %%",
              m.reachable_area_m2, m.pour_area_m2, m.edge_band_area_m2, 100.0 * m.coverage_ratio);
  for (const auto& p : m.passes)
    std::printf(", pass %d %.2f %%", p.pass + 1, 100.0 * p.coverage_ratio);
  std::printf("\nplanning took %.3f s\n", m.planning_time_s);
  for (const planner::PlanSegment& seg : plan.segments)
    if (seg.role == planner::SegmentRole::kLift)
      std::printf(
          "lift at t = %.1f s: set the machine down at (%.2f, %.2f) heading %.1f deg, on a piece "
          "of the slab no drive reaches (the lift is counted as %.0f s)\n",
          seg.start_s, seg.set_down.x_m, seg.set_down.y_m,
          seg.set_down.heading_rad * 180.0 / dynamics::kPi, seg.duration_s);
  // An issue of a pass that reached its coverage all the same is a note, not a hole.
  for (const auto& issue : plan.issues) {
    const bool finished = issue.pass >= 0 && issue.pass < static_cast<int>(m.passes.size()) &&
                          m.passes[issue.pass].coverage_ratio >= options.min_coverage;
    std::printf("%s: %s\n", finished ? "note" : "not covered", issue.message.c_str());
  }
  std::printf("plan %s\n", plan.status_message.c_str());
  return plan.status == planner::PlanStatus::kComplete ? 0 : kPlanIncomplete;
}

struct CheckArgs {
  std::string site_path, plan_path, machine_path;
  double min_coverage = 0.995;
  ImportFlags source;
};

int RunCheck(const CheckArgs& a) {
  // The threshold is a plan option's, checked as `trowel plan` checks it, before any input is read.
  planner::PlanOptions threshold;
  threshold.min_coverage = a.min_coverage;
  CheckPlanOptions(threshold, Naming::kFlag);
  const coverage::Site site = LoadSiteSource(a.site_path, a.source.Options()).site;
  planner::PlanRecord plan =
      ParsePlanJson(Ungzipped(ReadTextFile(a.plan_path), a.plan_path), a.plan_path);
  // Replayed with another machine the commands drive elsewhere, and the check says where.
  if (!a.machine_path.empty()) plan.machine = LoadMachine(a.machine_path);
  planner::CheckOptions options;
  options.min_coverage_ratio = a.min_coverage;
  const planner::CheckReport r = planner::CheckPlan(site, plan, options);
  auto verdict = [](bool ok) { return ok ? "ok  " : "FAIL"; };
  if (!a.machine_path.empty())
    std::printf("machine: %s (from %s, not the plan's)\n", plan.machine.name.c_str(),
                a.machine_path.c_str());
  std::printf(
      "%s replay: %d of %zu samples compared over %zu segments (%.1f s), max error %.3g m, "
      "%.3g rad\n",
      verdict(r.replay_ok), r.samples_compared, plan.trajectory.size(), plan.segments.size(),
      r.commands_end_s, r.max_replay_error_m, r.max_replay_heading_error_rad);
  // A lift is the plan's word that the machine is carried: the check replays it as a jump and
  // says how many there are, so that a reader sees what no drive does.
  if (r.lifts > 0)
    std::printf(
        "     lifts: %d, the machine carried between pieces of the slab (set down at rest, "
        "off everything)\n",
        r.lifts);
  std::printf("%s sampling: %zu samples, max spacing %.3f s\n", verdict(r.sampling_ok),
              plan.trajectory.size(), r.max_sample_spacing_s);
  // Within the check's 1 µm tolerance a disc touching an edge is shown as touching; a replay
  // that never ran, or ran off to no number, measured no clearance at all.
  char clearance[64] = "not measured";
  if (std::isfinite(r.min_clearance_m))
    std::snprintf(clearance, sizeof clearance, "%.4f m",
                  std::fabs(r.min_clearance_m) < 1e-6 ? 0.0 : r.min_clearance_m);
  std::printf("%s contact: %d violations, smallest disc clearance %s (planned %.4f m)\n",
              verdict(r.contact_ok), r.contact_violations, clearance, plan.clearance_m);
  if (plan.rotation_in_place)
    std::printf("ok   turning: turns in place allowed (%d segments turn tighter than radius L)\n",
                r.turns_in_place);
  else
    std::printf("%s turning: %d segments turn tighter than radius L (%g m), none allowed\n",
                verdict(r.turning_ok), r.turns_in_place, plan.machine.disc_half_spacing_m);
  std::printf("%s coverage: %.2f %% overall", verdict(r.coverage_ok), 100.0 * r.coverage_ratio);
  for (size_t k = 0; k < r.pass_coverage_ratio.size(); ++k)
    std::printf(", pass %zu %.2f %%", k + 1, 100.0 * r.pass_coverage_ratio[k]);
  std::printf(" (need %.2f %% per pass)\n", 100.0 * a.min_coverage);
  std::printf("     reachable %.3f m2 (slab less %.3g m, rows %.3g m apart); uncovered",
              r.reachable_area_m2, r.margin_m, r.coverage_row_spacing_m);
  for (size_t k = 0; k < r.passes.size(); ++k)
    std::printf("%s pass %zu %.3f m2", k == 0 ? "" : ",", k + 1, r.passes[k].uncovered_area_m2);
  std::printf("\n");
  std::printf(
      "%s labels: %d of %zu segments name a pass the plan lacks or a primitive their command "
      "does not drive\n",
      verdict(r.labels_ok), r.mislabelled_segments, plan.segments.size());
  if (r.figures_claimed) {
    // Each differing figure named, at most five of them.
    std::string which;
    for (size_t k = 0; k < r.figures_differing_names.size() && k < 5; ++k)
      which += (k ? ", " : "") + r.figures_differing_names[k];
    if (r.figures_differing_names.size() > 5) which += ", ...";
    if (!which.empty()) which += "; ";
    std::printf(
        "%s figures: %d of the plan's stated metrics differ from the check's own (%spath "
        "%.3f m)\n",
        verdict(r.figures_ok), r.figures_differing, which.c_str(), r.path_length_m);
  } else
    std::printf("ok   figures: the plan states no metrics\n");
  // Every problem once, the first (the report's first_violation) named so.
  for (size_t k = 0; k < r.problems.size(); ++k)
    std::printf("%s: %s\n", k == 0 ? "first problem" : "problem", r.problems[k].c_str());
  std::printf("%s\n", r.ok() ? "plan OK" : "plan FAILED");
  return r.ok() ? 0 : kCheckFailed;
}

}  // namespace

void AddPlanCommand(CLI::App& app) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* cmd =
      app.add_subcommand("plan", "Plan the finishing of a site; write plan JSON, SVG and GeoJSON");
  cmd->add_option("site", args->site_path,
                  "Site GeoJSON, or a CAD or GIS file (DXF, Shapefile, GeoPackage, KML, ...)")
      ->required();
  cmd->add_option("--machine", args->machine_path,
                  "Machine profile JSON (default: paper-reference)");
  cmd->add_option("--passes", args->passes, "Finishing passes (default 2)");
  cmd->add_option("--overlap", args->overlap,
                  "Lane overlap as a fraction of the swath (default 0.5)");
  cmd->add_option("--angle-deg", args->angle_deg,
                  "Lane direction of the first pass (default: best)");
  cmd->add_option("--lane-speed-mps", args->lane_speed_mps,
                  "Cruise speed on lanes (default: v_max)");
  cmd->add_flag("--no-rotation-in-place", args->no_rotation_in_place,
                "Never turn on the spot: three-point turns, pivot U-turns and sidesteps only");
  cmd->add_option("--clearance-m", args->clearance_m,
                  "Least distance every disc keeps from the slab's edges, blockouts and grown "
                  "obstacles, in [0.01, 0.5] m (default 0.01)");
  cmd->add_option("--min-coverage", args->min_coverage,
                  "Fraction of the reachable region each pass must cover, in (0, 1] (default "
                  "0.995); short of it, or failing the check, the plan is written but incomplete "
                  "(exit status 4)");
  cmd->add_option("-o,--output", args->out_json,
                  "Output plan JSON (gzip'd where the name ends in .gz)")
      ->required();
  cmd->add_option("--svg", args->out_svg, "Output picture");
  cmd->add_option("--geojson", args->out_geojson,
                  "Output path as GeoJSON (in the source's coordinates for an imported site)");
  cmd->add_option("--dxf", args->out_dxf,
                  "Output the plan as DXF in the drawing's units and coordinates (imported sites)");
  AddImportFlags(cmd, &args->source);
  cmd->callback([args] {
    const int status = RunPlan(*args);
    if (status != 0) throw CheckFailed(status);
  });
}

void AddCheckCommand(CLI::App& app) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* cmd = app.add_subcommand(
      "check", "Verify a plan by replaying it: coverage, contact, replay, sampling");
  cmd->add_option("site", args->site_path, "Site GeoJSON, or the CAD or GIS file it came from")
      ->required();
  cmd->add_option("plan", args->plan_path, "Plan JSON")->required();
  AddImportFlags(cmd, &args->source);
  cmd->add_option("--machine", args->machine_path,
                  "Machine profile JSON to replay with (default: the one the plan embeds)");
  cmd->add_option("--min-coverage", args->min_coverage,
                  "Coverage each pass must reach (default 0.995)");
  cmd->footer("Exit status: 0 where every part passes, 3 where one fails, 1 on bad input.");
  cmd->callback([args] {
    const int status = RunCheck(*args);
    if (status != 0) throw CheckFailed(status);
  });
}

}  // namespace trowel::cli
