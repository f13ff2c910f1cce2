#include "server/rest_inputs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "coverage/geometry.h"
#include "coverage/region.h"
#include "server/messages.h"
#include "server/output.h"
#include "server/plan_io.h"

namespace trowel::cli {

InterruptedRun ReadInterruptedPlan(const std::string& json, const std::string& source) {
  // The reading `trowel check` gives it: every field it needs present and sound.
  const planner::PlanRecord record = ParsePlanJson(json, source);
  v1::Plan message;
  std::string error;
  if (!server::FromJson(json, &message, /*ignore_unknown=*/true, &error))
    throw CommandError(source + ": not a plan: " + error);
  InterruptedRun run;
  run.site_name = message.site();
  if (message.has_metrics() && message.metrics().pour_area_m2() > 0.0)
    run.pour_area_m2 = message.metrics().pour_area_m2();
  run.options = server::PlanOptionsFromMessage(message.options());
  run.machine = record.machine;
  run.plan.passes = record.passes;
  run.plan.segments = record.segments;
  run.plan.end_s = record.segments.empty()
                       ? 0.0
                       : record.segments.back().start_s + record.segments.back().duration_s;
  if (record.segments.empty())
    throw CommandError(source + ": the plan has no segment: there is nothing to resume");
  run.earlier = record.before;
  run.plan.samples = record.trajectory;
  // (Not known where a boundary has no sample: the rest is then planned afresh.)
  run.plan.segment_starts = planner::SegmentStartStates(record.segments, record.trajectory);
  // (What the plan says of its passes, in pass order; not known where it says nothing of one.)
  if (record.claims && record.claims->passes &&
      record.claims->passes->size() == static_cast<size_t>(record.passes))
    for (size_t k = 0; k < record.claims->passes->size(); ++k) {
      const planner::PlanClaims::Pass& p = (*record.claims->passes)[k];
      if (p.pass != static_cast<int>(k)) {
        run.plan.pass_ratios.clear();
        break;
      }
      run.plan.pass_ratios.push_back(p.coverage_ratio);
    }
  return run;
}

std::vector<coverage::PolygonWithHoles> ReadDonePolygons(const std::string& geojson,
                                                         const std::string& source,
                                                         const coverage::Site& site) {
  using nlohmann::json;
  json doc;
  try {
    doc = json::parse(geojson);
  } catch (const json::exception&) {
    throw CommandError(source + ": not JSON");
  }
  if (!doc.is_object() || doc.value("type", json()) != "FeatureCollection" ||
      !doc.contains("features") || !doc["features"].is_array())
    throw CommandError(source + ": must be a GeoJSON FeatureCollection of polygons");
  std::vector<coverage::PolygonWithHoles> out;
  const json& features = doc["features"];
  for (size_t i = 0; i < features.size(); ++i) {
    const json& f = features[i];
    // Named as the user would look for it: by its index and, where it has one, its name.
    std::string feature = source + ": feature " + std::to_string(i);
    if (f.is_object() && f.contains("properties") && f["properties"].is_object() &&
        f["properties"].contains("name") && f["properties"]["name"].is_string())
      feature += " (\"" + f["properties"]["name"].get<std::string>() + "\")";
    if (!f.is_object() || !f.contains("geometry") || !f["geometry"].is_object())
      throw CommandError(feature + ": a Feature with a geometry is needed");
    const json& g = f["geometry"];
    const std::string type = g.value("type", std::string());
    if ((type != "Polygon" && type != "MultiPolygon") || !g.contains("coordinates") ||
        !g["coordinates"].is_array())
      throw CommandError(feature + ": the geometry must be a Polygon or a MultiPolygon, got \"" +
                         type + "\"");
    std::vector<json> polygons;
    if (type == "Polygon")
      polygons.push_back(g["coordinates"]);
    else
      for (const json& p : g["coordinates"]) polygons.push_back(p);
    for (size_t j = 0; j < polygons.size(); ++j) {
      const json& rings = polygons[j];
      // (A MultiPolygon's polygons each named, their rings counted from 0 in each.)
      const std::string where =
          type == "MultiPolygon" ? feature + ", polygon " + std::to_string(j) : feature;
      if (!rings.is_array() || rings.empty())
        throw CommandError(where + ": a polygon needs an outer ring");
      coverage::PolygonWithHoles polygon;
      for (size_t r = 0; r < rings.size(); ++r) {
        coverage::Ring ring;
        if (!rings[r].is_array()) throw CommandError(where + ": a ring must be an array");
        for (const json& q : rings[r]) {
          if (!q.is_array() || q.size() < 2 || !q[0].is_number() || !q[1].is_number() ||
              !std::isfinite(q[0].get<double>()) || !std::isfinite(q[1].get<double>()))
            throw CommandError(where + ": a position must be [x_m, y_m], finite numbers");
          const coverage::Point2 p{q[0].get<double>(), q[1].get<double>()};
          if (ring.points.empty() || p.x_m != ring.points.back().x_m ||
              p.y_m != ring.points.back().y_m)
            ring.points.push_back(p);
        }
        // (GeoJSON rings are closed: the last position repeats the first.)
        if (ring.points.size() < 2 || ring.points.front().x_m != ring.points.back().x_m ||
            ring.points.front().y_m != ring.points.back().y_m)
          throw CommandError(where + ": ring " + std::to_string(r) +
                             " is not closed (its last position must repeat its first)");
        ring.points.pop_back();
        // (Crossing first: a bowtie's halves can cancel to no area. A repeated point is no
        // crossing: the area's message names it.)
        const auto& p = ring.points;
        bool distinct = p.size() >= 3;
        for (size_t a = 0; distinct && a < p.size(); ++a)
          distinct = p[a].x_m != p[(a + 1) % p.size()].x_m || p[a].y_m != p[(a + 1) % p.size()].y_m;
        for (size_t a = 0; distinct && a < p.size(); ++a)
          for (size_t b = a + 2; b < p.size(); ++b) {
            if (a == 0 && b + 1 == p.size()) continue;  // (neighbours across the closing edge)
            if (coverage::DistanceBetweenSegments(p[a], p[(a + 1) % p.size()], p[b],
                                                  p[(b + 1) % p.size()]) <= 0.0)
              throw CommandError(where + ": ring " + std::to_string(r) + " crosses itself");
          }
        if (ring.points.size() < 3 || std::fabs(coverage::SignedArea(ring)) <= 0.0)
          throw CommandError(where + ": ring " + std::to_string(r) +
                             " needs at least 3 distinct points and an area");
        if (std::fabs(ring.points.front().x_m) > 1e6 || std::fabs(ring.points.front().y_m) > 1e6)
          throw CommandError(where +
                             ": coordinates beyond 1000 km: the file must be in the "
                             "site frame, in metres");
        (r == 0 ? polygon.outer : polygon.holes.emplace_back()) = std::move(ring);
      }
      coverage::Orient(&polygon);
      const double off_m2 = coverage::Area(coverage::Without({polygon}, {site.pour}));
      if (off_m2 >= coverage::Area(polygon) * (1.0 - 1e-9))
        throw CommandError(where +
                           ": the polygon lies wholly off the slab: the file must be in the "
                           "site's frame");
      out.push_back(std::move(polygon));
    }
  }
  return out;
}

planner::Resumption ReadResumption(const std::string& csv, const std::string& log_source,
                                   const InterruptedRun& run, const coverage::Site& site,
                                   std::vector<coverage::PolygonWithHoles> done,
                                   planner::LogReading* reading) {
  // A plan of another site would be resumed on this one's geometry with its own clock and
  // passes: refused where both are named and the names differ.
  if (!run.site_name.empty() && !site.name.empty() && run.site_name != site.name)
    throw CommandError("the plan is of the site \"" + run.site_name + "\", not of \"" + site.name +
                       "\": resume a plan on the site it was made for");
  // Nor where the slab is not the plan's (its pour area, which no option changes, differs), or
  // the plan drives off it: a plan of another site, where neither names its site (up to 2,000
  // of its samples looked at, evenly spread).
  const double pour_m2 = coverage::Area(site.pour);
  if (run.pour_area_m2 && std::fabs(*run.pour_area_m2 - pour_m2) > 1e-6 * std::max(1.0, pour_m2)) {
    char what[200];
    std::snprintf(what, sizeof what,
                  "the plan is of a slab of %.2f m2, and this site's is %.2f m2: resume a plan on "
                  "the site it was made for",
                  *run.pour_area_m2, pour_m2);
    throw CommandError(what);
  }
  const std::vector<dynamics::Sample>& samples = run.plan.samples;
  const size_t stride = std::max<size_t>(1, samples.size() / 2000);
  for (size_t i = 0; i < samples.size(); i += stride) {
    const dynamics::State& q = samples[i].state;
    if (!coverage::Contains(site.pour, coverage::Point2{q.x_m, q.y_m})) {
      char where[200];
      std::snprintf(where, sizeof where,
                    "the plan drives off this site's slab (at (%.2f, %.2f), t = %.1f s): resume "
                    "a plan on the site it was made for",
                    q.x_m, q.y_m, samples[i].t_s);
      throw CommandError(where);
    }
  }
  std::string error;
  const std::optional<planner::ResumeLog> log = planner::ParseResumeLog(csv, log_source, &error);
  if (!log) throw CommandError(error);
  planner::Resumption resume;
  try {
    resume =
        planner::ResumptionFromLog(*log, run.plan, site, run.machine, std::move(done), reading);
  } catch (const std::invalid_argument& e) {
    throw CommandError(e.what());
  }
  if (run.earlier) {
    // The earlier part first, then the log's, nothing swept across from the one to the other.
    std::vector<planner::LoggedPose> logged = run.earlier->logged;
    const size_t join = logged.size();
    logged.insert(logged.end(), resume.before.logged.begin(), resume.before.logged.end());
    if (join < logged.size() && join > 0) logged[join].after_gap = true;
    resume.before.logged = std::move(logged);
    resume.before.done.insert(resume.before.done.begin(), run.earlier->done.begin(),
                              run.earlier->done.end());
  }
  return resume;
}

}  // namespace trowel::cli
