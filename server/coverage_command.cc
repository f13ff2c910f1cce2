// `trowel coverage`: the coverage stages of the pipeline on one site: reachable region, edge
// bands, boustrophedon cells and lanes per pass, with how much of the reachable region the lanes'
// swaths cover. Writes the JSON described in docs/formats.md ("Coverage output") and, on request, a
// picture.
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "coverage/plan.h"
#include "dynamics/machine.h"
#include "server/commands.h"
#include "server/inputs.h"
#include "server/output.h"
#include "server/svg.h"

namespace trowel::cli {
namespace {

using nlohmann::json;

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
};

// Coordinates to 0.1 mm: finer than any site is drawn, and it keeps the files readable.
double Round(double v) { return std::round(v * 1e4) / 1e4; }

json PointJson(coverage::Point2 p) { return {{"x_m", Round(p.x_m)}, {"y_m", Round(p.y_m)}}; }

json RingJson(const coverage::Ring& ring) {
  json out = json::array();
  for (const coverage::Point2& p : ring.points) out.push_back({Round(p.x_m), Round(p.y_m)});
  return out;
}

json PolygonJson(const coverage::PolygonWithHoles& polygon) {
  json holes = json::array();
  for (const coverage::Ring& hole : polygon.holes) holes.push_back(RingJson(hole));
  return {{"outer", RingJson(polygon.outer)}, {"holes", holes}};
}

json RegionJson(const coverage::Region& region) {
  json out = json::array();
  for (const auto& polygon : region) out.push_back(PolygonJson(polygon));
  return out;
}

json RatioJson(const coverage::CoverageReport& report) {
  json per_pass = json::array();
  for (const auto& p : report.passes) per_pass.push_back(p.coverage_ratio);
  return {{"overall", report.coverage_ratio}, {"per_pass", per_pass}};
}

json PlanJson(const coverage::Site& site, const dynamics::Machine& machine,
              const coverage::Footprint& footprint, const coverage::CoverageOptions& options,
              const coverage::CoveragePlan& plan) {
  double lane_length = 0.0, perimeter_length = 0.0;
  int link_count = 0;
  json passes = json::array();
  for (const coverage::PassPlan& pass : plan.passes) {
    json cells = json::array(), lanes = json::array(), links = json::array(), runs = json::array();
    for (const coverage::Cell& cell : pass.decomposition.cells)
      cells.push_back(
          {{"id", cell.id},
           {"area_m2", cell.area_m2},
           {"neighbours", cell.neighbours},
           {"polygon", {{"outer", RingJson(cell.boundary)}, {"holes", json::array()}}}});
    for (const coverage::Lane& lane : pass.lanes) {
      lane_length += lane.length_m();
      lanes.push_back({{"cell", lane.cell},
                       {"start", PointJson(lane.start)},
                       {"end", PointJson(lane.end)},
                       {"length_m", Round(lane.length_m())}});
    }
    for (const coverage::Link& link : pass.links)
      links.push_back({{"cell", link.cell},
                       {"after_lane", link.lane_before},
                       {"start", PointJson(link.start)},
                       {"end", PointJson(link.end)}});
    link_count += static_cast<int>(pass.links.size());
    for (const coverage::PerimeterRun& run : pass.perimeter_runs) {
      perimeter_length += run.length_m();
      runs.push_back({{"path", RingJson(run.path)}, {"length_m", Round(run.length_m())}});
    }
    passes.push_back({{"pass", pass.pass},
                      {"sweep_angle_rad", pass.sweep_angle_rad},
                      {"cell_count", pass.decomposition.cells.size()},
                      {"lane_count", pass.lanes.size()},
                      {"cells", cells},
                      {"lanes", lanes},
                      {"links", links},
                      {"perimeter_runs", runs}});
  }
  json bands = json::array();
  for (const auto& band : plan.region.edge_bands)
    bands.push_back({{"area_m2", band.area_m2}, {"polygon", PolygonJson(band.polygon)}});

  json out;
  out["site"] = site.name;
  out["machine"] = machine.name;
  out["footprint"] = {{"disc_radius_m", footprint.disc_radius_m},
                      {"half_spacing_m", footprint.half_spacing_m},
                      {"reach_m", footprint.reach_m()},
                      {"swath_width_m", footprint.swath_width_m()},
                      {"gap_width_m", footprint.gap_width_m()}};
  coverage::LaneOptions lane_options;
  lane_options.overlap = options.overlap;
  out["options"] = {{"passes", options.passes},
                    {"overlap", options.overlap},
                    {"cross_passes", options.cross_passes},
                    {"perimeter_runs", options.perimeter_runs},
                    {"lane_spacing_m", coverage::LaneSpacing_m(footprint, lane_options)},
                    {"sweep_angle_rad", plan.passes.empty() ? 0.0 : plan.passes[0].sweep_angle_rad},
                    {"sweep_angle_source", options.sweep_angle_rad ? "given" : "fewest lanes"}};
  out["metrics"] = {{"pour_area_m2", plan.region.pour_area_m2},
                    {"reachable_area_m2", plan.region.reachable_area_m2},
                    {"edge_band_area_m2", plan.region.edge_band_area_m2},
                    {"obstacle_area_m2", plan.region.obstacle_area_m2},
                    {"cell_count", plan.cell_count()},
                    {"lane_count", plan.lane_count()},
                    {"link_count", link_count},
                    {"lane_length_m", lane_length},
                    {"perimeter_length_m", perimeter_length},
                    {"lane_coverage_ratio", RatioJson(plan.lane_coverage)},
                    {"lanes_only_coverage_ratio", RatioJson(plan.lanes_only_coverage)}};
  out["reachable_region"] = RegionJson(plan.region.reachable);
  out["admissible_centres"] = RegionJson(plan.region.admissible_centres);
  out["edge_bands"] = bands;
  out["passes"] = passes;
  if (plan.sweep_search) {
    json candidates = json::array();
    for (const auto& c : plan.sweep_search->candidates)
      candidates.push_back({{"sweep_angle_rad", c.sweep_angle_rad},
                            {"altitude_m", c.altitude_m},
                            {"lane_count", c.lane_count},
                            {"cell_count", c.cell_count}});
    out["sweep_search"] = {{"best_sweep_angle_rad", plan.sweep_search->best_sweep_angle_rad},
                           {"candidates", candidates}};
  }
  return out;
}

std::vector<svg::Point> SvgRing(const coverage::Ring& ring) {
  std::vector<svg::Point> out;
  for (const auto& p : ring.points) out.push_back({p.x_m, p.y_m});
  return out;
}

std::vector<std::vector<svg::Point>> SvgRings(const coverage::PolygonWithHoles& polygon) {
  std::vector<std::vector<svg::Point>> rings = {SvgRing(polygon.outer)};
  for (const auto& hole : polygon.holes) rings.push_back(SvgRing(hole));
  return rings;
}

std::string Picture(const coverage::Site& site, const coverage::CoveragePlan& plan,
                    const std::string& title) {
  svg::Canvas canvas(900.0, 30.0);
  svg::Style slab;
  slab.stroke = "#555";
  slab.fill = "#eeeeee";
  slab.stroke_width_px = 1.5;
  canvas.Rings(SvgRings(site.pour), slab);

  // Pass 0's cells, tinted in turn so their walls show.
  if (!plan.passes.empty()) {
    int k = 0;
    for (const auto& cell : plan.passes[0].decomposition.cells) {
      svg::Style style;
      style.stroke = "#8c8c8c";
      style.stroke_width_px = 0.6;
      style.fill = svg::PaletteColour(k++);
      style.opacity = 0.12;
      canvas.Polygon(SvgRing(cell.boundary), style);
    }
  }
  svg::Style band;
  band.stroke = "none";
  band.fill = "#ff7f0e";
  band.opacity = 0.85;
  for (const auto& b : plan.region.edge_bands) canvas.Rings(SvgRings(b.polygon), band);
  svg::Style reach;
  reach.stroke = "#2ca02c";
  reach.stroke_width_px = 0.8;
  reach.dash = "4 2";
  for (const auto& p : plan.region.reachable) canvas.Rings(SvgRings(p), reach);

  for (const auto& pass : plan.passes) {
    svg::Style lane;
    lane.stroke = svg::PaletteColour(pass.pass == 0 ? 0 : pass.pass + 3);
    lane.stroke_width_px = 1.0;
    lane.opacity = pass.pass == 0 ? 0.9 : 0.5;
    for (const auto& l : pass.lanes)
      canvas.Polyline({{l.start.x_m, l.start.y_m}, {l.end.x_m, l.end.y_m}}, lane);
    svg::Style link = lane;
    link.dash = "2 2";
    for (const auto& l : pass.links)
      canvas.Polyline({{l.start.x_m, l.start.y_m}, {l.end.x_m, l.end.y_m}}, link);
  }
  svg::Style obstacle;
  obstacle.stroke = "#222";
  obstacle.fill = "#444";
  for (const auto& o : site.obstacles) {
    if (o.is_circle())
      canvas.Circle({o.centre.x_m, o.centre.y_m}, o.radius_m, obstacle);
    else
      canvas.Rings(SvgRings(o.polygon), obstacle);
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
    canvas.Legend("pass " + std::to_string(k) + " lanes",
                  svg::PaletteColour(static_cast<int>(k) + 3));
  canvas.Legend("obstacles", "#444");
  return canvas.Render(title);
}

void RunCoverage(const CoverageArgs& a) {
  const coverage::Site site = LoadSite(a.site_path);
  const dynamics::Machine machine = LoadMachine(a.machine_path);
  coverage::Footprint footprint;
  footprint.disc_radius_m = machine.ring_outer_radius_m;
  footprint.half_spacing_m = machine.disc_half_spacing_m;
  std::string error;
  if (!footprint.IsValid(&error)) throw CommandError(a.machine_path + ": " + error);

  coverage::CoverageOptions options;
  options.passes = a.passes;
  options.overlap = a.overlap;
  options.cross_passes = !a.same_direction;
  options.perimeter_runs = !a.no_perimeter;
  if (a.angle_deg) {
    if (!std::isfinite(*a.angle_deg)) throw CommandError("--angle-deg must be a finite number");
    options.sweep_angle_rad = *a.angle_deg * kDegree;
  }
  if (a.passes < 1 || a.passes > 32)
    throw CommandError("--passes must be 1..32, got " + std::to_string(a.passes));
  coverage::LaneOptions lane_options;
  lane_options.overlap = a.overlap;
  if (!lane_options.IsValid(&error)) throw CommandError("--overlap: " + error);

  const coverage::CoveragePlan plan = coverage::PlanCoverage(site, footprint, options);
  std::vector<PendingFile> files = {
      {a.out_json, PlanJson(site, machine, footprint, options, plan).dump(1) + "\n"}};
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
  cmd->add_option("site", args->site_path, "Site GeoJSON (site frame, metres)")->required();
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
