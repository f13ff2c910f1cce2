#include "server/job_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "coverage/region.h"
#include "dynamics/machine.h"
#include "server/inputs.h"
#include "server/messages.h"
#include "server/output.h"
#include "server/plan_io.h"
#include "server/svg.h"

namespace trowel::cli {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

// Where a value sits in the job file, for messages: `zones[2] ("Z3")`.
std::string Where(const std::string& list, size_t i, const json& item) {
  std::string out = list + "[" + std::to_string(i) + "]";
  if (item.is_object() && item.contains("name") && item["name"].is_string())
    out += " (\"" + item["name"].get<std::string>() + "\")";
  return out;
}

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& where, const std::string& what) const {
    throw CommandError(source_ + ": " + (where.empty() ? "" : where + ": ") + what);
  }

  // The object's keys must be among `allowed`; those in `required` must be there.
  void Keys(const json& object, const std::string& where, const std::set<std::string>& allowed,
            const std::set<std::string>& required) const {
    if (!object.is_object()) Fail(where, "must be an object");
    for (const auto& [key, value] : object.items())
      if (!allowed.count(key)) Fail(where, "unknown key \"" + key + "\"");
    for (const std::string& key : required)
      if (!object.contains(key)) Fail(where, "missing key \"" + key + "\"");
  }

  double Number(const json& object, const std::string& key, const std::string& where) const {
    const json& v = object.at(key);
    if (!v.is_number()) Fail(where, key + " must be a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) Fail(where, key + " must be finite");
    return d;
  }

  std::string Text(const json& object, const std::string& key, const std::string& where) const {
    const json& v = object.at(key);
    if (!v.is_string()) Fail(where, key + " must be a string");
    return v.get<std::string>();
  }

  bool Flag(const json& object, const std::string& key, const std::string& where) const {
    const json& v = object.at(key);
    if (!v.is_boolean()) Fail(where, key + " must be true or false");
    return v.get<bool>();
  }

  coverage::Ring RingOf(const json& points, const std::string& where) const {
    if (!points.is_array()) Fail(where, "a ring must be a list of [x, y] points");
    coverage::Ring ring;
    for (size_t i = 0; i < points.size(); ++i) {
      const json& p = points[i];
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
        Fail(where, "point " + std::to_string(i) + " must be [x, y] in metres");
      const coverage::Point2 q{p[0].get<double>(), p[1].get<double>()};
      if (!std::isfinite(q.x_m) || !std::isfinite(q.y_m))
        Fail(where, "point " + std::to_string(i) + " is not finite");
      if (!ring.points.empty() && ring.points.back().x_m == q.x_m &&
          ring.points.back().y_m == q.y_m)
        continue;
      ring.points.push_back(q);
    }
    if (ring.points.size() > 1 && ring.points.front().x_m == ring.points.back().x_m &&
        ring.points.front().y_m == ring.points.back().y_m)
      ring.points.pop_back();
    return ring;
  }

  // One ring of points, or a list of rings (outer first, then holes).
  coverage::PolygonWithHoles PolygonOf(const json& v, const std::string& where) const {
    if (!v.is_array() || v.empty())
      Fail(where, "polygon must be a list of [x, y] points or of rings");
    coverage::PolygonWithHoles polygon;
    const bool rings = v[0].is_array() && !v[0].empty() && v[0][0].is_array();
    if (!rings) {
      polygon.outer = RingOf(v, where + ": polygon");
    } else {
      polygon.outer = RingOf(v[0], where + ": polygon ring 0");
      for (size_t i = 1; i < v.size(); ++i)
        polygon.holes.push_back(RingOf(v[i], where + ": polygon ring " + std::to_string(i)));
    }
    coverage::Orient(&polygon);
    return polygon;
  }

 private:
  std::string source_;
};

std::string Relative(const std::string& base_dir, const std::string& path) {
  if (path.empty() || path.front() == '/' || base_dir.empty()) return path;
  return (std::filesystem::path(base_dir) / path).string();
}

}  // namespace

planner::Job ParseJob(const std::string& text, const std::string& source,
                      const std::string& base_dir, bool files_allowed) {
  const Reader in(source);
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw CommandError(source + ": not JSON: " + e.what());
  }
  in.Keys(doc, "", {"name", "site", "zones", "passes", "machines", "separation_m", "options"},
          {"site", "zones", "passes", "machines"});
  planner::Job job;
  if (doc.contains("name")) job.name = in.Text(doc, "name", "");

  // The site: a path relative to the job file, or the FeatureCollection itself.
  const json& site = doc["site"];
  if (site.is_string() && !files_allowed) {
    in.Fail("site",
            "must be the site FeatureCollection itself here, not a path (the service "
            "reads no files)");
  } else if (site.is_string()) {
    const std::string path = Relative(base_dir, site.get<std::string>());
    job.site = LoadSite(path);
  } else if (site.is_object()) {
    job.site = ParseSite(site.dump(), source + ": site");
  } else {
    in.Fail("site", "must be a path or a site FeatureCollection");
  }

  const json& zones = doc["zones"];
  if (!zones.is_array() || zones.empty()) in.Fail("zones", "must be a list of at least one zone");
  for (size_t i = 0; i < zones.size(); ++i) {
    const std::string where = Where("zones", i, zones[i]);
    in.Keys(zones[i], where, {"name", "polygon", "placed_at_s"},
            {"name", "polygon", "placed_at_s"});
    planner::JobZone z;
    z.name = in.Text(zones[i], "name", where);
    z.polygon = in.PolygonOf(zones[i]["polygon"], where);
    z.placed_at_s = in.Number(zones[i], "placed_at_s", where);
    job.zones.push_back(z);
  }

  const json& passes = doc["passes"];
  if (!passes.is_array() || passes.empty())
    in.Fail("passes", "must be a list of at least one pass");
  for (size_t i = 0; i < passes.size(); ++i) {
    const std::string where = Where("passes", i, passes[i]);
    in.Keys(passes[i], where, {"name", "earliest_s", "latest_s"}, {"earliest_s", "latest_s"});
    planner::JobPass p;
    p.name = passes[i].contains("name") ? in.Text(passes[i], "name", where)
                                        : "pass " + std::to_string(i);
    p.earliest_s = in.Number(passes[i], "earliest_s", where);
    p.latest_s = in.Number(passes[i], "latest_s", where);
    if (!(p.latest_s > p.earliest_s))
      in.Fail(where, "latest_s (" + std::to_string(p.latest_s) + ") is not after earliest_s (" +
                         std::to_string(p.earliest_s) + ")");
    job.passes.push_back(p);
  }

  const json& machines = doc["machines"];
  if (!machines.is_array() || machines.empty())
    in.Fail("machines", "must be a list of at least one machine");
  for (size_t i = 0; i < machines.size(); ++i) {
    const std::string where = Where("machines", i, machines[i]);
    in.Keys(machines[i], where, {"name", "profile", "entry", "available_from_s"},
            {"name", "entry"});
    planner::JobMachine m;
    m.name = in.Text(machines[i], "name", where);
    const json profile = machines[i].contains("profile") ? machines[i]["profile"] : json();
    std::string error;
    if (profile.is_null()) {
      m.machine = dynamics::Machine{};
    } else if (profile.is_string() && !files_allowed) {
      in.Fail(where,
              "profile must be null or a profile object here, not a path (the service "
              "reads no files)");
    } else if (profile.is_string()) {
      auto read = dynamics::ReadMachineFile(Relative(base_dir, profile.get<std::string>()), &error);
      if (!read) in.Fail(where + ": profile", error);
      m.machine = *read;
    } else if (profile.is_object()) {
      auto read = dynamics::ParseMachineJson(profile.dump(), &error);
      if (!read) in.Fail(where + ": profile", error);
      m.machine = *read;
    } else {
      in.Fail(where, "profile must be null, a path or a profile object");
    }
    const json& entry = machines[i]["entry"];
    in.Keys(entry, where + ": entry", {"x_m", "y_m", "heading_rad"}, {"x_m", "y_m", "heading_rad"});
    m.entry = {in.Number(entry, "x_m", where + ": entry"),
               in.Number(entry, "y_m", where + ": entry"),
               in.Number(entry, "heading_rad", where + ": entry")};
    if (machines[i].contains("available_from_s"))
      m.available_from_s = in.Number(machines[i], "available_from_s", where);
    job.machines.push_back(m);
  }

  if (doc.contains("separation_m")) job.separation_m = in.Number(doc, "separation_m", "");
  if (doc.contains("options")) {
    const json& o = doc["options"];
    in.Keys(o, "options",
            {"overlap", "cross_passes", "rotation_in_place", "clearance_m", "min_coverage"}, {});
    if (o.contains("overlap")) job.options.overlap = in.Number(o, "overlap", "options");
    if (o.contains("cross_passes"))
      job.options.cross_passes = in.Flag(o, "cross_passes", "options");
    if (o.contains("rotation_in_place"))
      job.options.rotation_in_place = in.Flag(o, "rotation_in_place", "options");
    if (o.contains("clearance_m")) job.options.clearance_m = in.Number(o, "clearance_m", "options");
    if (o.contains("min_coverage"))
      job.options.min_coverage = in.Number(o, "min_coverage", "options");
  }
  job.options.passes = static_cast<int>(job.passes.size());
  std::string error;
  if (!planner::ValidateJob(job, &error)) throw CommandError(source + ": " + error);
  return job;
}

planner::Job LoadJob(const std::string& path) {
  const std::string text = ReadTextFile(path);
  return ParseJob(text, path, std::filesystem::path(path).parent_path().string());
}

v1::Schedule ScheduleToMessage(const planner::Job& job, const planner::Schedule& s) {
  v1::Schedule out;
  out.set_job(job.name);
  out.set_status(s.status == planner::ScheduleStatus::kComplete ? "complete" : "incomplete");
  out.set_status_message(s.status_message);
  v1::ScheduleMetrics* metrics = out.mutable_metrics();
  for (const planner::MachineSchedule& m : s.machines) {
    v1::MachineSchedule* q = out.add_machines();
    q->set_name(m.name);
    q->set_idle_s(m.idle_s);
    if (!m.plan.trajectory.empty()) *q->mutable_plan() = server::PlanToMessage(m.plan);
    (*metrics->mutable_idle_s())[m.name] = m.idle_s;
  }
  for (const planner::JobAssignment& a : s.assignments) {
    v1::JobAssignment* q = out.add_assignments();
    q->set_zone(job.zones[static_cast<size_t>(a.zone)].name);
    q->set_pass(job.passes[static_cast<size_t>(a.pass)].name);
    q->set_pass_index(a.pass);
    q->set_part(a.part);
    q->set_part_count(a.part_count);
    q->set_machine(job.machines[static_cast<size_t>(a.machine)].name);
    q->set_start_s(a.start_s);
    q->set_end_s(a.end_s);
    q->set_window_start_s(a.window_start_s);
    q->set_window_end_s(a.window_end_s);
    q->set_coverage_ratio(a.checked_coverage_ratio);
    q->set_slab_coverage_ratio(a.checked_slab_coverage_ratio);
    q->set_part_coverage_ratio(a.planned_coverage_ratio);
  }
  metrics->set_makespan_s(s.metrics.makespan_s);
  if (s.metrics.least_separation_m)
    metrics->mutable_least_separation_m()->set_value(*s.metrics.least_separation_m);
  metrics->set_least_window_slack_s(s.metrics.least_window_slack_s);
  metrics->set_parts_per_zone(s.metrics.parts_per_zone);
  metrics->set_planning_time_s(s.metrics.planning_time_s);
  for (const planner::JobIssue& i : s.issues) {
    v1::JobIssue* q = out.add_issues();
    if (i.zone >= 0) q->set_zone(job.zones[static_cast<size_t>(i.zone)].name);
    if (i.pass >= 0) q->set_pass(job.passes[static_cast<size_t>(i.pass)].name);
    q->set_message(i.message);
    q->set_shortfall_s(i.shortfall_s);
  }
  out.set_machines_needed(s.machines_needed);
  return out;
}

std::string ScheduleToJson(const planner::Job& job, const planner::Schedule& schedule) {
  return server::ToJson(ScheduleToMessage(job, schedule), /*pretty=*/true) + "\n";
}

namespace {

const char* kMachineColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                 "#ff7f0e", "#17becf", "#8c564b", "#e377c2"};

std::string Colour(size_t m) { return kMachineColours[m % 8]; }

std::string Hours(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f h", s / 3600.0);
  return b;
}

}  // namespace

std::string ScheduleMapSvg(const planner::Job& job, const planner::Schedule& s) {
  svg::Canvas canvas(1000.0);
  canvas.Rings(job.site.pour, {"#555", 1.5, "#f4f1ea", 1.0, ""});
  // Zones shaded by when they open: the first lightest.
  double first = 1e300, last = -1e300;
  for (const planner::JobZone& z : job.zones) {
    first = std::min(first, z.placed_at_s);
    last = std::max(last, z.placed_at_s);
  }
  for (const planner::JobZone& z : job.zones) {
    const double f = last > first ? (z.placed_at_s - first) / (last - first) : 0.0;
    const int grey = static_cast<int>(235 - 90 * f);
    char fill[16];
    std::snprintf(fill, sizeof fill, "#%02x%02x%02x", grey, grey, 255);
    canvas.Rings(z.polygon, {"#333", 1.0, fill, 0.8, "6 3"});
    double cx = 0.0, cy = 0.0;
    for (const auto& p : z.polygon.outer.points) cx += p.x_m, cy += p.y_m;
    cx /= static_cast<double>(z.polygon.outer.points.size());
    cy /= static_cast<double>(z.polygon.outer.points.size());
    canvas.Text({cx, cy}, z.name + " opens " + Hours(z.placed_at_s + job.passes.front().earliest_s),
                13.0, "#222");
  }
  for (const coverage::Obstacle& o : job.site.obstacles)
    canvas.Rings(coverage::ObstacleShape(o), {"#000", 1.0, "#444", 1.0, ""});
  for (size_t m = 0; m < s.machines.size(); ++m) {
    const auto& t = s.machines[m].plan.trajectory;
    canvas.Legend(s.machines[m].name, Colour(m));
    if (t.empty()) continue;
    std::vector<svg::Point2> path;
    for (const dynamics::Sample& q : t) path.push_back({q.state.x_m, q.state.y_m});
    canvas.Polyline(path, {Colour(m), 1.0, "none", 0.75, ""});
    canvas.Heading({t.front().state.x_m, t.front().state.y_m}, t.front().state.heading_rad, 18.0,
                   {Colour(m), 2.5, "none", 1.0, ""});
  }
  return canvas.Render((job.name.empty() ? std::string("job") : job.name) + ": " +
                       std::to_string(s.machines.size()) + " machine(s), makespan " +
                       Hours(s.metrics.makespan_s) + ", " + s.status_message);
}

std::string ScheduleGanttSvg(const planner::Job& job, const planner::Schedule& s) {
  const double left = 150.0, right = 30.0, top = 50.0, row = 46.0, width = 1100.0;
  double t_max = s.metrics.makespan_s;
  for (const planner::JobAssignment& a : s.assignments) t_max = std::max(t_max, a.window_end_s);
  t_max = std::max(t_max, 1.0);
  const double height = top + row * static_cast<double>(job.machines.size()) + 50.0;
  auto x = [&](double t) { return left + (width - left - right) * t / t_max; };
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o << "<text x=\"10\" y=\"20\" font-size=\"14\">"
    << svg::Escape(job.name.empty() ? "job" : job.name)
    << ": machines against time; each bar a (zone, pass) part, the pale band behind it its "
       "window</text>\n";
  // Hour ticks.
  const double step = t_max > 12 * 3600.0 ? 7200.0 : (t_max > 3 * 3600.0 ? 3600.0 : 900.0);
  for (double t = 0.0; t <= t_max + 1e-9; t += step) {
    o << "<line x1=\"" << x(t) << "\" y1=\"" << top - 8 << "\" x2=\"" << x(t) << "\" y2=\""
      << height - 40 << "\" stroke=\"#ddd\"/>\n";
    o << "<text x=\"" << x(t) << "\" y=\"" << height - 25 << "\" text-anchor=\"middle\">"
      << Hours(t) << "</text>\n";
  }
  for (size_t m = 0; m < job.machines.size(); ++m) {
    const double y = top + row * static_cast<double>(m);
    o << "<text x=\"10\" y=\"" << y + row / 2 + 4 << "\">" << svg::Escape(job.machines[m].name)
      << "</text>\n";
    if (m < s.machines.size())
      for (const planner::PlanSegment& seg : s.machines[m].plan.segments)
        if (seg.role == planner::SegmentRole::kWait)
          o << "<rect x=\"" << x(seg.start_s) << "\" y=\"" << y + row / 2 - 1 << "\" width=\""
            << std::max(0.5, x(seg.start_s + seg.duration_s) - x(seg.start_s))
            << "\" height=\"2\" fill=\"#bbb\"/>\n";
  }
  for (const planner::JobAssignment& a : s.assignments) {
    const double y = top + row * static_cast<double>(a.machine);
    o << "<rect x=\"" << x(a.window_start_s) << "\" y=\"" << y + 4 << "\" width=\""
      << x(a.window_end_s) - x(a.window_start_s) << "\" height=\"" << row - 8 << "\" fill=\""
      << Colour(static_cast<size_t>(a.machine)) << "\" opacity=\"0.12\"/>\n";
    const bool late = a.end_s > a.window_end_s + 1e-6;
    o << "<rect x=\"" << x(a.start_s) << "\" y=\"" << y + 10 << "\" width=\""
      << std::max(1.0, x(a.end_s) - x(a.start_s)) << "\" height=\"" << row - 20 << "\" fill=\""
      << Colour(static_cast<size_t>(a.machine)) << "\" stroke=\"" << (late ? "red" : "black")
      << "\" stroke-width=\"" << (late ? 2 : 0.5) << "\"/>\n";
    o << "<text x=\"" << x(a.start_s) + 2 << "\" y=\"" << y + row / 2 + 4
      << "\" fill=\"white\" font-size=\"10\">"
      << svg::Escape(job.zones[static_cast<size_t>(a.zone)].name + " " +
                     job.passes[static_cast<size_t>(a.pass)].name);
    if (a.part_count > 1) o << " " << a.part + 1 << "/" << a.part_count;
    o << "</text>\n";
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace trowel::cli
