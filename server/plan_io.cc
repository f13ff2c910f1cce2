#include "server/plan_io.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <nlohmann/json.hpp>

#include "planner/trajectory.h"
#include "server/messages.h"
#include "server/output.h"
#include "server/svg.h"

namespace trowel::cli {
namespace {

using nlohmann::ordered_json;

// The keys of a machine object in a plan file, as the profile reader wants them: every field of
// the Machine message but `name` present, no other key, numbers where numbers belong. The
// message cannot say which of its numbers were missing from the text, so this reads the text's
// own object; the values are then checked from the message (server::MachineFromMessage).
void CheckProfileKeys(const google::protobuf::Struct& object,
                      const google::protobuf::Descriptor& type, const std::string& prefix,
                      const std::string& source) {
  using google::protobuf::FieldDescriptor;
  auto fail = [&](const std::string& key, const std::string& what) {
    google::protobuf::Value quoted;
    quoted.set_string_value(prefix + key);  // printed as JSON: escaped, one line
    throw CommandError(source + ": machine profile key " + server::ToJson(quoted, false) + ": " +
                       what);
  };
  for (const auto& [key, value] : object.fields())
    if (!type.FindFieldByName(key)) fail(key, "unknown key");
  for (int i = 0; i < type.field_count(); ++i) {
    const FieldDescriptor& field = *type.field(i);
    const auto found = object.fields().find(field.name());
    if (found == object.fields().end()) {
      if (field.name() != "name") fail(field.name(), "missing");
      continue;
    }
    const google::protobuf::Value& value = found->second;
    if (field.type() == FieldDescriptor::TYPE_DOUBLE) {
      if (!field.is_repeated() && !value.has_number_value()) fail(field.name(), "must be a number");
      if (field.is_repeated())
        for (const google::protobuf::Value& v : value.list_value().values())
          if (!v.has_number_value()) fail(field.name(), "must hold numbers");
    }
    if (field.type() == FieldDescriptor::TYPE_MESSAGE &&
        field.message_type() != google::protobuf::Value::descriptor()) {
      if (!value.has_struct_value()) fail(field.name(), "must be an object");
      CheckProfileKeys(value.struct_value(), *field.message_type(), prefix + field.name() + ".",
                       source);
    }
  }
}

}  // namespace

std::string PlanToJson(const planner::Plan& plan) {
  return server::ToJson(server::PlanToMessage(plan), /*pretty=*/true) + "\n";
}

namespace {

// The one of `labels` whose name is `text`; `what` names the field in the error.
// @throws CommandError listing the names (and "lift", read apart).
template <typename Label>
Label LabelOf(const std::string& text, std::initializer_list<Label> labels,
              const char* (*name)(Label), const std::string& what) {
  std::string names;
  for (const Label label : labels) {
    if (text == name(label)) return label;
    names += std::string(name(label)) + ", ";
  }
  throw CommandError(what + " \"" + text + "\" is not one of " + names + "lift");
}

}  // namespace

planner::PlanRecord ParsePlanJson(const std::string& text, const std::string& source) {
  // Two readings of one text: as a generic JSON object, to name a missing field (proto3 cannot
  // tell a missing number from a zero), and as the Plan message, for the values and their types.
  google::protobuf::Struct doc;
  if (!server::FromJson(text, &doc, false, nullptr))
    throw CommandError(source + ": not a plan (invalid JSON or not an object)");
  using Fields = google::protobuf::Map<std::string, google::protobuf::Value>;
  auto need = [&](const Fields& object, const char* key,
                  const std::string& where) -> const google::protobuf::Value& {
    const auto found = object.find(key);
    if (found == object.end())
      throw CommandError(source + ": " + where + "missing \"" + key + "\"");
    return found->second;
  };
  auto object_of = [](const google::protobuf::Value& v) -> const Fields& {
    return v.struct_value().fields();  // an empty object when v is not one
  };
  // The commonest slip: the site given twice.
  if (const auto type = doc.fields().find("type");
      type != doc.fields().end() && type->second.string_value() == "FeatureCollection")
    throw CommandError(source + ": is a GeoJSON FeatureCollection (a site?), not a plan");
  const google::protobuf::Value& machine_json = need(doc.fields(), "machine", "");
  const google::protobuf::Value& options_json = need(doc.fields(), "options", "");
  need(object_of(options_json), "step_s", "options: ");
  need(object_of(options_json), "passes", "options: ");
  const google::protobuf::Value& segments_json = need(doc.fields(), "segments", "");
  const google::protobuf::Value& trajectory_json = need(doc.fields(), "trajectory", "");
  if (!segments_json.has_list_value() || !trajectory_json.has_list_value())
    throw CommandError(source + ": segments and trajectory must be arrays");
  const auto& segment_list = segments_json.list_value().values();
  for (int i = 0; i < segment_list.size(); ++i)
    for (const char* key : {"pass", "start_s", "duration_s", "theta1_rad", "theta2_rad",
                            "omega1_radps", "omega2_radps"})
      need(object_of(segment_list[i]), key, "segments[" + std::to_string(i) + "]: ");
  const auto& trajectory_list = trajectory_json.list_value().values();
  for (int i = 0; i < trajectory_list.size(); ++i)
    for (const char* key : {"t_s", "x_m", "y_m", "heading_rad", "u_mps", "w_mps", "omega_radps"})
      need(object_of(trajectory_list[i]), key, "trajectory[" + std::to_string(i) + "]: ");

  v1::Plan plan;
  std::string error;
  if (!server::FromJson(text, &plan, /*ignore_unknown=*/true, &error))
    throw CommandError(source + ": not a plan: " + error);
  planner::PlanRecord record;
  // The profile, its faults named as in a profile file.
  if (!machine_json.has_struct_value())
    throw CommandError(source + ": machine: machine profile must be a JSON object");
  CheckProfileKeys(machine_json.struct_value(), *v1::Machine::descriptor(), "",
                   source + ": machine");
  record.machine = server::MachineFromMessage(plan.machine(), true, source + ": machine");

  auto finite = [&](double v, const char* key, const std::string& where) {
    if (!std::isfinite(v))
      throw CommandError(source + ": " + where + "\"" + key + "\" must be a finite number");
    return v;
  };
  record.step_s = finite(plan.options().step_s().value(), "step_s", "options: ");
  record.passes = plan.options().passes().value();
  // Plans written before the option existed turned in place as they pleased.
  record.rotation_in_place =
      !plan.options().has_rotation_in_place() || plan.options().rotation_in_place().value();
  // The planned clearance, a margin off the reachable region; plans written before the option
  // existed were made for 0.01 m.
  const Fields& options = object_of(options_json);
  if (const auto found = options.find("clearance_m"); found != options.end()) {
    if (!found->second.has_number_value())
      throw CommandError(source + ": options: \"clearance_m\" must be a number");
    record.clearance_m = finite(found->second.number_value(), "clearance_m", "options: ");
    if (record.clearance_m < 0.0 || record.clearance_m > 1.0)
      throw CommandError(source + ": options: clearance_m must be between 0 and 1 m");
  }
  if (!(record.step_s > 0.0) || record.passes < 1 || record.passes > 32)
    throw CommandError(source + ": options: step_s must be positive and passes between 1 and 32");
  double replay_steps = 0.0;
  for (int i = 0; i < plan.segments_size(); ++i) {
    const std::string where = "segments[" + std::to_string(i) + "]: ";
    const v1::PlanSegment& s = plan.segments(i);
    planner::PlanSegment seg;
    seg.pass = s.pass();
    seg.start_s = finite(s.start_s(), "start_s", where);
    seg.duration_s = finite(s.duration_s(), "duration_s", where);
    seg.command = {finite(s.theta1_rad(), "theta1_rad", where),
                   finite(s.theta2_rad(), "theta2_rad", where),
                   finite(s.omega1_radps(), "omega1_radps", where),
                   finite(s.omega2_radps(), "omega2_radps", where)};
    if (!(seg.duration_s >= 0.0))
      throw CommandError(source + ": " + where + "duration_s must not be negative");
    if (s.role() == "lift" || s.primitive() == "lift") {
      // A lift is replayed as a jump to its set-down pose, so the pose must be there.
      if (s.role() != "lift" || s.primitive() != "lift")
        throw CommandError(source + ": " + where + "a lift has primitive and role \"lift\"");
      const auto& segment_fields = object_of(segment_list[i]);
      const auto found = segment_fields.find("set_down");
      if (found == segment_fields.end())
        throw CommandError(source + ": " + where + "a lift needs \"set_down\"");
      for (const char* key : {"x_m", "y_m", "heading_rad"})
        need(object_of(found->second), key, where + "set_down: ");
      seg.role = planner::SegmentRole::kLift;
      seg.set_down.x_m = finite(s.set_down().x_m(), "x_m", where + "set_down: ");
      seg.set_down.y_m = finite(s.set_down().y_m(), "y_m", where + "set_down: ");
      seg.set_down.heading_rad =
          finite(s.set_down().heading_rad(), "heading_rad", where + "set_down: ");
      record.segments.push_back(seg);
      continue;
    }
    // The labels the check holds against the commands (planner/check.h, "labels").
    seg.primitive = LabelOf(
        s.primitive(),
        {dynamics::Primitive::kLine, dynamics::Primitive::kArc, dynamics::Primitive::kRotate},
        dynamics::PrimitiveName, source + ": " + where + "primitive");
    seg.role = LabelOf(s.role(),
                       {planner::SegmentRole::kLane, planner::SegmentRole::kTurn,
                        planner::SegmentRole::kTransit, planner::SegmentRole::kWait},
                       planner::SegmentRoleName, source + ": " + where + "role");
    record.segments.push_back(seg);
    replay_steps += std::ceil(seg.duration_s / record.step_s);
  }
  // The figures the plan states of itself, which the check measures again.
  // Only the figures the file holds are stated (proto3 reads an absent number as 0).
  if (const auto found = doc.fields().find("metrics"); found != doc.fields().end()) {
    const Fields& stated = object_of(found->second);
    const v1::PlanMetrics& m = plan.metrics();
    auto figure = [&](const char* key, double value) -> std::optional<double> {
      return stated.find(key) != stated.end() ? std::optional<double>(value) : std::nullopt;
    };
    planner::PlanClaims claims;
    claims.duration_s = figure("duration_s", m.duration_s());
    claims.path_length_m = figure("path_length_m", m.path_length_m());
    claims.reachable_area_m2 = figure("reachable_area_m2", m.reachable_area_m2());
    claims.covered_area_m2 = figure("covered_area_m2", m.covered_area_m2());
    claims.coverage_ratio = figure("coverage_ratio", m.coverage_ratio());
    claims.lift_count = figure("lift_count", m.lift_count());
    if (stated.find("pass_coverage") != stated.end()) {
      claims.passes.emplace();
      for (const v1::PassCoverage& p : m.pass_coverage()) {
        planner::PlanClaims::Pass c{p.pass(), p.covered_area_m2(), p.coverage_ratio(), {}, {}};
        // A plan of the rest states its parts; any other plan states none (zeros), and one that
        // does is held to them.
        if (plan.has_resumed() || p.covered_before_m2() != 0.0)
          c.covered_before_m2 = p.covered_before_m2();
        if (plan.has_resumed() || p.covered_by_rest_m2() != 0.0)
          c.covered_by_rest_m2 = p.covered_by_rest_m2();
        claims.passes->push_back(c);
      }
    }
    record.claims = claims;
  }
  // The check replays every segment at the plan's step; a tampered duration or step must not
  // make that run for days.
  if (replay_steps > kMaxReplaySteps) {
    char message[200];
    std::snprintf(message, sizeof message,
                  "replaying the segments takes %.3g simulator steps, beyond the limit of %.3g",
                  replay_steps, kMaxReplaySteps);
    throw CommandError(source + ": " + message);
  }
  for (int i = 0; i < plan.trajectory_size(); ++i) {
    const std::string where = "trajectory[" + std::to_string(i) + "]: ";
    const v1::TrajectorySample& s = plan.trajectory(i);
    dynamics::Sample sample;
    sample.t_s = finite(s.t_s(), "t_s", where);
    sample.state = {finite(s.x_m(), "x_m", where),
                    finite(s.y_m(), "y_m", where),
                    finite(s.heading_rad(), "heading_rad", where),
                    finite(s.u_mps(), "u_mps", where),
                    finite(s.w_mps(), "w_mps", where),
                    finite(s.omega_radps(), "omega_radps", where)};
    if (!record.trajectory.empty() && !(sample.t_s > record.trajectory.back().t_s))
      throw CommandError(source + ": " + where + "time does not increase");
    record.trajectory.push_back(sample);
  }
  // A plan of the rest of a run: what it counts as done before it.
  if (plan.has_resumed()) {
    const planner::Resumption r = server::ResumedFromMessage(plan.resumed());
    for (size_t i = 0; i < r.before.logged.size(); ++i) {
      const std::string where = "resumed.logged[" + std::to_string(i) + "]: ";
      const planner::LoggedPose& q = r.before.logged[i];
      finite(q.t_s, "t_s", where);
      finite(q.x_m, "x_m", where);
      finite(q.y_m, "y_m", where);
      finite(q.heading_rad, "heading_rad", where);
      if (q.pass < 0 || q.pass >= record.passes)
        throw CommandError(source + ": " + where + "pass " + std::to_string(q.pass) +
                           " is not one of the plan's");
    }
    for (size_t i = 0; i < r.before.done.size(); ++i) {
      const coverage::PolygonWithHoles& d = r.before.done[i];
      const std::string where = "resumed.done[" + std::to_string(i) + "]: ";
      if (d.outer.points.size() < 3)
        throw CommandError(source + ": " + where + "a polygon needs at least 3 points");
      std::vector<const coverage::Ring*> rings{&d.outer};
      for (const coverage::Ring& h : d.holes) rings.push_back(&h);
      for (const coverage::Ring* ring : rings)
        for (const coverage::Point2& q : ring->points) {
          finite(q.x_m, "x_m", where);
          finite(q.y_m, "y_m", where);
        }
    }
    record.before = r.before;
    record.resumed =
        planner::PlanRecord::Resumed{finite(r.resumed_at_s, "resumed_at_s", "resumed: "),
                                     r.first_pass, finite(r.start.x_m, "x_m", "resumed.start: "),
                                     finite(r.start.y_m, "y_m", "resumed.start: "),
                                     finite(r.start.heading_rad, "heading_rad", "resumed.start: ")};
  }
  return record;
}

std::string PlanSvg(const planner::Plan& plan, const coverage::Site& site) {
  svg::Canvas canvas(1100.0, 30.0);
  svg::Style slab{"#555", 1.5, "#f4f1ea", 1.0, ""};
  canvas.Rings(site.pour, slab);
  svg::Style band{"none", 0.0, "#f6c28b", 0.8, ""};
  for (const auto& b : plan.coverage.region.edge_bands) canvas.Rings(b.polygon, band);
  svg::Style obstacle{"#222", 1.0, "#444", 1.0, ""};
  for (const auto& o : site.obstacles) {
    if (o.is_circle())
      canvas.Circle(o.centre, o.radius_m, obstacle);
    else
      canvas.Polygon(o.polygon.outer, obstacle);
  }
  svg::Style cell{"#999", 0.6, "none", 1.0, "3 3"};
  for (const auto& p : plan.coverage.passes)
    for (const auto& c : p.decomposition.cells) canvas.Polygon(c.boundary, cell);
  // A plan of the rest of a run: the logged path before it, faint grey, and the done polygons.
  if (plan.resumed) {
    svg::Style done{"#7a7", 0.8, "#cfe8cf", 0.6, ""};
    for (const auto& d : plan.resumed->before.done) canvas.Rings(d, done);
    std::vector<coverage::Point2> points;
    auto flush = [&]() {
      if (points.size() > 1) canvas.Polyline(points, {"#aaa", 0.8, "none", 0.7, ""});
      points.clear();
    };
    for (const planner::LoggedPose& q : plan.resumed->before.logged) {
      if (q.after_gap) flush();
      points.push_back({q.x_m, q.y_m});
    }
    flush();
  }
  // The driven path, split into runs of one pass and role.
  for (const planner::TrajectoryRun& run : planner::RunsOf(plan.segments, plan.trajectory)) {
    std::vector<coverage::Point2> points;
    for (size_t j = run.first; j <= run.last; ++j)
      points.push_back({plan.trajectory[j].state.x_m, plan.trajectory[j].state.y_m});
    const bool lane = run.role == planner::SegmentRole::kLane,
               transit = run.role == planner::SegmentRole::kTransit;
    if (run.role == planner::SegmentRole::kLift) {
      // Carried, not driven: a line from where the machine is lifted to where it is set down.
      canvas.Polyline(points, {"#d95f02", 2.0, "none", 1.0, "1 4"});
      if (!points.empty()) canvas.Text(points.back(), "set down", 12);
      continue;
    }
    svg::Style s{transit ? "#111" : svg::PaletteColour(run.pass), lane ? 1.2 : 0.9, "none",
                 transit ? 0.9 : 0.8, transit ? "6 3" : (lane ? "" : "2 2")};
    canvas.Polyline(points, s);
  }
  if (!plan.trajectory.empty()) {
    const auto& a = plan.trajectory.front().state;
    const auto& b = plan.trajectory.back().state;
    svg::Style mark{"#000", 2.0, "none", 1.0, ""};
    canvas.Circle({a.x_m, a.y_m},
                  plan.machine.disc_half_spacing_m + plan.machine.ring_outer_radius_m,
                  {"#0a0", 2.0, "none", 1.0, ""});
    canvas.Heading({a.x_m, a.y_m}, a.heading_rad, 22, mark);
    canvas.Text({a.x_m, a.y_m}, "start", 12);
    canvas.Circle({b.x_m, b.y_m},
                  plan.machine.disc_half_spacing_m + plan.machine.ring_outer_radius_m,
                  {"#c00", 2.0, "none", 1.0, ""});
    canvas.Text({b.x_m, b.y_m}, "end", 12);
  }
  for (size_t k = 0; k < plan.metrics.passes.size(); ++k)
    canvas.Legend("pass " + std::to_string(k + 1) + " lanes (solid) and turns (dotted)",
                  svg::PaletteColour(static_cast<int>(k)));
  canvas.Legend("transits (dashed)", "#111");
  if (plan.resumed) {
    canvas.Legend("logged before the interruption", "#aaa");
    if (!plan.resumed->before.done.empty()) canvas.Legend("finished by other means", "#7a7");
  }
  if (plan.metrics.lift_count > 0)
    canvas.Legend("lifts (dotted): carried between pieces of the slab no drive joins", "#d95f02");
  canvas.Legend("edge bands: left for the edger", "#f6c28b");
  canvas.Legend("obstacles", "#444");
  // (A rest's ideal and lower bound are the whole job's: it says where it takes over instead.)
  char timing[160];
  if (plan.resumed)
    std::snprintf(timing, sizeof timing, "taken over at t = %.0f s on pass %d",
                  plan.resumed->resumed_at_s, plan.resumed->first_pass + 1);
  else
    std::snprintf(timing, sizeof timing, "ideal %.0f s, lower bound %.0f s",
                  plan.metrics.ideal_duration_s, plan.metrics.lower_bound_duration_s);
  char title[400];
  std::snprintf(title, sizeof title,
                "trowel %s: %s, %d passes, %.0f s (%s), coverage%s %.2f %%, %s",
                plan.resumed ? "rest" : "plan",
                plan.site_name.empty() ? "site" : plan.site_name.c_str(), plan.options.passes,
                plan.metrics.duration_s, timing, plan.resumed ? " with what was done" : "",
                100.0 * plan.metrics.coverage_ratio, planner::PlanStatusName(plan.status));
  return canvas.Render(title);
}

std::string PlanGeoJson(const planner::Plan& plan) {
  ordered_json features = ordered_json::array();
  for (const planner::TrajectoryRun& run : planner::RunsOf(plan.segments, plan.trajectory)) {
    ordered_json coordinates = ordered_json::array();
    for (size_t j = run.first; j <= run.last; ++j)
      coordinates.push_back({plan.trajectory[j].state.x_m, plan.trajectory[j].state.y_m});
    features.push_back(
        {{"type", "Feature"},
         {"properties", {{"pass", run.pass}, {"role", planner::SegmentRoleName(run.role)}}},
         {"geometry", {{"type", "LineString"}, {"coordinates", coordinates}}}});
  }
  ordered_json doc = {
      {"type", "FeatureCollection"}, {"name", plan.site_name + " path"}, {"features", features}};
  return doc.dump() + "\n";
}

}  // namespace trowel::cli
