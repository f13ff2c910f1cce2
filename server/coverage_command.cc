// `trowel coverage`: the coverage stages of the pipeline on one site: reachable region, edge
// bands, boustrophedon cells and lanes per pass, with how much of the reachable region the lanes'
// swaths cover. Writes the JSON described in docs/formats.md ("Coverage output") and, on request, a
// picture.
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coverage/plan.h"
#include "dynamics/machine.h"
#include "planner/plan.h"
#include "server/commands.h"
#include "server/inputs.h"
#include "server/messages.h"
#include "server/output.h"
#include "server/svg.h"

namespace trowel::cli {
namespace {

constexpr double kDegree = M_PI / 180.0;

struct CoverageArgs {
  std::string site_path;
  std::string machine_path;
  int passes = coverage::CoverageOptions{}.passes;
  double overlap = coverage::CoverageOptions{}.overlap;
  std::optional<double> angle_deg;
  bool same_direction = false;
  bool no_perimeter = false;
  std::string out_json;
  std::string out_svg;
  ImportFlags source;
};

std::string Picture(const coverage::Site& site, const coverage::CoveragePlan& plan,
                    const std::string& title) {
  svg::Canvas canvas(900.0, 30.0);
  svg::Style slab;
  slab.stroke = "#555";
  slab.fill = "#eeeeee";
  slab.stroke_width_px = 1.5;
  canvas.Rings(site.pour, slab);

  // Pass 0's cells, tinted in turn so their walls show.
  if (!plan.passes.empty()) {
    int k = 0;
    for (const auto& cell : plan.passes[0].decomposition.cells) {
      svg::Style style;
      style.stroke = "#8c8c8c";
      style.stroke_width_px = 0.6;
      style.fill = svg::PaletteColour(k++);
      style.opacity = 0.12;
      canvas.Polygon(cell.boundary, style);
    }
  }
  svg::Style band;
  band.stroke = "none";
  band.fill = "#ff7f0e";
  band.opacity = 0.85;
  for (const auto& b : plan.region.edge_bands) canvas.Rings(b.polygon, band);
  svg::Style reach;
  reach.stroke = "#2ca02c";
  reach.stroke_width_px = 0.8;
  reach.dash = "4 2";
  for (const auto& p : plan.region.reachable) canvas.Rings(p, reach);

  for (const auto& pass : plan.passes) {
    svg::Style lane;
    lane.stroke = svg::PaletteColour(pass.pass == 0 ? 0 : pass.pass + 3);
    lane.stroke_width_px = 1.0;
    lane.opacity = pass.pass == 0 ? 0.9 : 0.5;
    for (const auto& l : pass.lanes) canvas.Polyline({l.start, l.end}, lane);
    svg::Style link = lane;
    link.dash = "2 2";
    for (const auto& l : pass.links) canvas.Polyline({l.start, l.end}, link);
  }
  svg::Style obstacle;
  obstacle.stroke = "#222";
  obstacle.fill = "#444";
  for (const auto& o : site.obstacles) {
    if (o.is_circle())
      canvas.Circle(o.centre, o.radius_m, obstacle);
    else
      canvas.Rings(o.polygon, obstacle);
  }
  if (site.entry) {
    svg::Style arrow;
    arrow.stroke = "#d62728";
    arrow.stroke_width_px = 2.0;
    canvas.Heading({site.entry->x_m, site.entry->y_m}, site.entry->heading_rad, 22, arrow);
    canvas.Text({site.entry->x_m, site.entry->y_m}, "entry", 11, "#d62728");
  }
  canvas.Legend("slab (site frame, m)", "#cccccc");
  canvas.Legend("edge bands: no disc reaches (hand / edger)", "#ff7f0e");
  canvas.Legend("reachable region outline", "#2ca02c");
  canvas.Legend("pass 0 cells (tinted) and lanes", svg::PaletteColour(0));
  for (size_t k = 1; k < plan.passes.size(); ++k)
    canvas.Legend("pass " + std::to_string(k + 1) + " lanes",
                  svg::PaletteColour(static_cast<int>(k) + 3));
  canvas.Legend("obstacles", "#444");
  return canvas.Render(title);
}

void RunCoverage(const CoverageArgs& a) {
  CheckAngleDeg(a.angle_deg, "--angle-deg");
  const coverage::Site site = LoadSiteSource(a.site_path, a.source.Options()).site;
  const dynamics::Machine machine = LoadMachine(a.machine_path);
  CheckWritable({a.out_json, a.out_svg});
  const coverage::Footprint footprint = planner::CoverageFootprintOf(machine);
  std::string error;
  if (!footprint.IsValid(&error)) throw CommandError(a.machine_path + ": " + error);

  coverage::CoverageOptions options;
  options.passes = a.passes;
  options.overlap = a.overlap;
  options.cross_passes = !a.same_direction;
  options.perimeter_runs = !a.no_perimeter;
  if (a.angle_deg) options.sweep_angle_rad = *a.angle_deg * kDegree;
  CheckCoverageOptions(options);

  const coverage::CoveragePlan plan = coverage::PlanCoverage(site, footprint, options);
  std::vector<PendingFile> files = {
      {a.out_json,
       server::ToJson(server::CoverageToMessage(site, machine, footprint, options, plan),
                      /*pretty=*/true) +
           "\n"}};
  if (!a.out_svg.empty()) {
    const std::string title = "trowel coverage: " + (site.name.empty() ? a.site_path : site.name) +
                              " (" + machine.name + ")";
    files.push_back({a.out_svg, Picture(site, plan, title)});
  }
  CommitAll(files);

  std::printf(
      "%s: pour %.2f m2, reachable %.2f m2, edge bands %.2f m2; %d passes, %d cells, %d lanes; "
      "lane coverage %.4f",
      site.name.empty() ? a.site_path.c_str() : site.name.c_str(), plan.region.pour_area_m2,
      plan.region.reachable_area_m2, plan.region.edge_band_area_m2, options.passes,
      plan.cell_count(), plan.lane_count(), plan.lane_coverage.coverage_ratio);
  for (const auto& p : plan.lane_coverage.passes)
    std::printf(" [pass %d %.4f]", p.pass, p.coverage_ratio);
  std::printf("\n");
  if (plan.region.reachable.empty())
    std::printf("warning: no machine-centre position fits on this slab; all of it is edge band\n");
}

}  // namespace

void AddCoverageCommand(CLI::App& app) {
  auto args = std::make_shared<CoverageArgs>();
  CLI::App* cmd = app.add_subcommand(
      "coverage", "Reachable region, edge bands, boustrophedon cells and lanes of a site");
  cmd->add_option("site", args->site_path,
                  "Site GeoJSON (site frame, metres), or a CAD or GIS file")
      ->required();
  AddImportFlags(cmd, &args->source);
  cmd->add_option("--machine", args->machine_path,
                  "Machine profile JSON (default: paper-reference)");
  cmd->add_option("--passes", args->passes, "Finishing passes (default 2)");
  cmd->add_option("--overlap", args->overlap,
                  "Fraction of the swath shared by neighbouring lanes, [0, 1) (default 0.5)");
  cmd->add_option("--angle-deg", args->angle_deg,
                  "Lane direction of the first pass, degrees CCW from +x (default: fewest lanes)");
  cmd->add_flag(
      "--same-direction", args->same_direction,
      "Run every pass in the first pass's direction (default: each at 90 deg to the last)");
  cmd->add_flag("--no-perimeter", args->no_perimeter,
                "Leave out the perimeter (edging) run of each pass");
  cmd->add_option("-o,--output", args->out_json, "Output JSON")->required();
  cmd->add_option("--svg", args->out_svg, "Output picture");
  cmd->callback([args] { RunCoverage(*args); });
}

}  // namespace trowel::cli
