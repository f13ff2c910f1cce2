#include "server/messages.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>

#include "server/inputs.h"
#include "server/output.h"

namespace trowel::server {
namespace {

// +0.0 for −0.0, every other value unchanged. The JSON printer writes −0.0 as 0 (a proto3 zero),
// so without this a plan read back from its file would differ from the message in the sign of
// some zeros; with it the file and the message are the same plan, bit for bit.
double Canonical(double v) { return v + 0.0; }

void RingToMessage(const coverage::Ring& ring, v1::Ring* out) {
  for (const coverage::Point2& p : ring.points) {
    v1::Point2* q = out->add_points();
    q->set_x_m(Canonical(p.x_m));
    q->set_y_m(Canonical(p.y_m));
  }
}

void PolygonToMessage(const coverage::PolygonWithHoles& polygon, v1::Polygon* out) {
  RingToMessage(polygon.outer, out->mutable_outer());
  for (const coverage::Ring& h : polygon.holes) RingToMessage(h, out->add_holes());
}

// The coverage output's coordinates: to 0.1 mm, finer than any site is drawn, and it keeps the
// file readable.
double Rounded(double v) { return std::round(v * 1e4) / 1e4; }

void PointToMessage(coverage::Point2 p, v1::Point2* out) {
  out->set_x_m(Rounded(p.x_m));
  out->set_y_m(Rounded(p.y_m));
}

// A ring of the coverage output: [[x_m, y_m], ...].
void RingToList(const coverage::Ring& ring, google::protobuf::ListValue* out) {
  for (const coverage::Point2& p : ring.points) {
    google::protobuf::ListValue* pair = out->add_values()->mutable_list_value();
    pair->add_values()->set_number_value(Rounded(p.x_m));
    pair->add_values()->set_number_value(Rounded(p.y_m));
  }
}

void CoveragePolygonToMessage(const coverage::PolygonWithHoles& polygon, v1::CoveragePolygon* out) {
  RingToList(polygon.outer, out->mutable_outer());
  for (const coverage::Ring& h : polygon.holes) RingToList(h, out->add_holes());
}

void RatioToMessage(const coverage::CoverageReport& report, v1::CoverageRatio* out) {
  out->set_overall(report.coverage_ratio);
  for (const auto& p : report.passes) out->add_per_pass(p.coverage_ratio);
}

}  // namespace

std::string ToJson(const google::protobuf::Message& message, bool pretty) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = pretty;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string json;
  // Printing a message we built cannot fail (no Any of unknown type here).
  (void)google::protobuf::util::MessageToJsonString(message, &json, options);
  return json;
}

bool FromJson(const std::string& json, google::protobuf::Message* message, bool ignore_unknown,
              std::string* error) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = ignore_unknown;
  const auto status = google::protobuf::util::JsonStringToMessage(json, message, options);
  if (status.ok()) return true;
  if (error) *error = std::string(status.message());
  return false;
}

v1::Machine MachineToMessage(const dynamics::Machine& m) {
  v1::Machine out;
  out.set_name(m.name);
  out.set_mass_kg(Canonical(m.mass_kg));
  if (m.yaw_inertia_kg_m2)
    out.mutable_yaw_inertia_kg_m2()->set_number_value(Canonical(*m.yaw_inertia_kg_m2));
  else
    out.mutable_yaw_inertia_kg_m2()->set_null_value(google::protobuf::NULL_VALUE);
  out.set_ring_inner_radius_m(Canonical(m.ring_inner_radius_m));
  out.set_ring_outer_radius_m(Canonical(m.ring_outer_radius_m));
  out.set_disc_half_spacing_m(Canonical(m.disc_half_spacing_m));
  for (double w : m.disc_speed_radps) out.add_disc_speed_radps(w);
  out.set_tilt_limit_rad(Canonical(m.tilt_limit_rad));
  v1::Mortar* mortar = out.mutable_mortar();
  mortar->set_stiffness_n_per_m3(Canonical(m.mortar.stiffness_n_per_m3));
  mortar->set_friction(Canonical(m.mortar.friction));
  mortar->set_steel_surface_energy_j_per_m2(Canonical(m.mortar.steel_surface_energy_j_per_m2));
  mortar->set_mortar_surface_energy_j_per_m2(Canonical(m.mortar.mortar_surface_energy_j_per_m2));
  mortar->set_asperity_radius_m(Canonical(m.mortar.asperity_radius_m));
  mortar->set_stick_ratio(Canonical(m.mortar.stick_ratio));
  return out;
}

dynamics::Machine MachineFromMessage(const v1::Machine& message, bool present,
                                     const std::string& source) {
  if (!present) return dynamics::Machine{};
  // What a message can hold and a profile file cannot, named as the profile reader names it
  // (dynamics::ParseMachineJson) and in its order; then the reader's checks of the values.
  auto fail = [&](const char* key, const std::string& what) {
    throw cli::CommandError(source + ": machine profile key \"" + key + "\": " + what);
  };
  dynamics::Machine m;
  m.name = message.name();
  m.mass_kg = message.mass_kg();
  if (message.has_yaw_inertia_kg_m2()) {
    const google::protobuf::Value& inertia = message.yaw_inertia_kg_m2();
    if (inertia.has_number_value())
      m.yaw_inertia_kg_m2 = inertia.number_value();
    else if (!inertia.has_null_value())
      fail("yaw_inertia_kg_m2", "must be a number or null");
  }
  m.ring_inner_radius_m = message.ring_inner_radius_m();
  m.ring_outer_radius_m = message.ring_outer_radius_m();
  m.disc_half_spacing_m = message.disc_half_spacing_m();
  m.tilt_limit_rad = message.tilt_limit_rad();
  if (message.disc_speed_radps_size() != 2)
    fail("disc_speed_radps", "must be an array of two numbers [left, right]");
  m.disc_speed_radps = {message.disc_speed_radps(0), message.disc_speed_radps(1)};
  if (!message.has_mortar()) fail("mortar", "missing");
  const v1::Mortar& mortar = message.mortar();
  m.mortar.stiffness_n_per_m3 = mortar.stiffness_n_per_m3();
  m.mortar.friction = mortar.friction();
  m.mortar.steel_surface_energy_j_per_m2 = mortar.steel_surface_energy_j_per_m2();
  m.mortar.mortar_surface_energy_j_per_m2 = mortar.mortar_surface_energy_j_per_m2();
  m.mortar.asperity_radius_m = mortar.asperity_radius_m();
  m.mortar.stick_ratio = mortar.stick_ratio();
  std::string error;
  if (!dynamics::ValidateMachine(m, &error)) throw cli::CommandError(source + ": " + error);
  return m;
}

planner::PlanOptions PlanOptionsFromMessage(const v1::PlanOptions& m) {
  planner::PlanOptions o;
  if (m.has_passes()) o.passes = m.passes().value();
  if (m.has_overlap()) o.overlap = m.overlap().value();
  if (m.has_cross_passes()) o.cross_passes = m.cross_passes().value();
  if (m.has_sweep_angle_rad()) o.sweep_angle_rad = m.sweep_angle_rad().value();
  if (m.has_lane_speed_mps()) o.lane_speed_mps = m.lane_speed_mps().value();
  if (m.has_rotation_in_place()) o.rotation_in_place = m.rotation_in_place().value();
  if (m.has_min_coverage()) o.min_coverage = m.min_coverage().value();
  if (m.has_clearance_m()) o.clearance_m = m.clearance_m().value();
  if (m.has_step_s()) o.step_s = m.step_s().value();
  if (m.has_sample_period_s()) o.sample_period_s = m.sample_period_s().value();
  return o;
}

v1::Plan PlanToMessage(const planner::Plan& plan) {
  v1::Plan out;
  out.set_site(plan.site_name);
  *out.mutable_machine() = MachineToMessage(plan.machine);

  const planner::PlanOptions& o = plan.options;
  v1::PlanOptions* options = out.mutable_options();
  options->mutable_passes()->set_value(o.passes);
  options->mutable_overlap()->set_value(Canonical(o.overlap));
  options->mutable_cross_passes()->set_value(o.cross_passes);
  if (o.sweep_angle_rad)
    options->mutable_sweep_angle_rad()->set_value(Canonical(*o.sweep_angle_rad));
  options->mutable_lane_speed_mps()->set_value(Canonical(plan.lane_speed_mps));
  options->mutable_rotation_in_place()->set_value(o.rotation_in_place);
  options->mutable_min_coverage()->set_value(Canonical(o.min_coverage));
  options->mutable_clearance_m()->set_value(Canonical(o.clearance_m));
  options->mutable_step_s()->set_value(Canonical(o.step_s));
  options->mutable_sample_period_s()->set_value(Canonical(o.sample_period_s));

  const planner::PlanMetrics& m = plan.metrics;
  v1::PlanMetrics* metrics = out.mutable_metrics();
  metrics->set_pour_area_m2(Canonical(m.pour_area_m2));
  metrics->set_reachable_area_m2(Canonical(m.reachable_area_m2));
  metrics->set_edge_band_area_m2(Canonical(m.edge_band_area_m2));
  metrics->set_covered_area_m2(Canonical(m.covered_area_m2));
  metrics->set_coverage_ratio(Canonical(m.coverage_ratio));
  for (const planner::PassMetrics& p : m.passes) {
    v1::PassCoverage* q = metrics->add_pass_coverage();
    q->set_pass(p.pass);
    q->set_covered_area_m2(Canonical(p.covered_area_m2));
    q->set_coverage_ratio(Canonical(p.coverage_ratio));
    q->set_covered_before_m2(Canonical(p.covered_before_m2));
    q->set_covered_by_rest_m2(Canonical(p.covered_by_rest_m2));
  }
  metrics->set_path_length_m(Canonical(m.path_length_m));
  metrics->set_duration_s(Canonical(m.duration_s));
  metrics->set_lane_count(m.lane_count);
  metrics->set_turn_count(m.turn_count);
  metrics->set_lift_count(m.lift_count);
  metrics->set_lower_bound_duration_s(Canonical(m.lower_bound_duration_s));
  metrics->set_planning_time_s(Canonical(m.planning_time_s));
  metrics->set_ideal_duration_s(Canonical(m.ideal_duration_s));

  out.mutable_segments()->Reserve(static_cast<int>(plan.segments.size()));
  for (const planner::PlanSegment& s : plan.segments) {
    v1::PlanSegment* q = out.add_segments();
    const bool lift = s.role == planner::SegmentRole::kLift;
    q->set_primitive(lift ? "lift" : dynamics::PrimitiveName(s.primitive));
    q->set_role(planner::SegmentRoleName(s.role));
    q->set_pass(s.pass);
    q->set_start_s(Canonical(s.start_s));
    q->set_duration_s(Canonical(s.duration_s));
    q->set_theta1_rad(Canonical(s.command.theta1_rad));
    q->set_theta2_rad(Canonical(s.command.theta2_rad));
    q->set_omega1_radps(Canonical(s.command.omega1_radps));
    q->set_omega2_radps(Canonical(s.command.omega2_radps));
    if (lift) {
      q->mutable_set_down()->set_x_m(Canonical(s.set_down.x_m));
      q->mutable_set_down()->set_y_m(Canonical(s.set_down.y_m));
      q->mutable_set_down()->set_heading_rad(Canonical(s.set_down.heading_rad));
    }
  }
  out.mutable_trajectory()->Reserve(static_cast<int>(plan.trajectory.size()));
  for (const dynamics::Sample& s : plan.trajectory) {
    v1::TrajectorySample* q = out.add_trajectory();
    q->set_t_s(Canonical(s.t_s));
    q->set_x_m(Canonical(s.state.x_m));
    q->set_y_m(Canonical(s.state.y_m));
    q->set_heading_rad(Canonical(s.state.heading_rad));
    q->set_u_mps(Canonical(s.state.u_mps));
    q->set_w_mps(Canonical(s.state.w_mps));
    q->set_omega_radps(Canonical(s.state.omega_radps));
  }
  for (const coverage::EdgeBand& b : plan.coverage.region.edge_bands) {
    v1::EdgeBand* q = out.add_edge_bands();
    q->set_area_m2(Canonical(b.area_m2));
    PolygonToMessage(b.polygon, q->mutable_polygon());
  }
  for (const planner::PlanIssue& i : plan.issues) {
    v1::PlanIssue* q = out.add_issues();
    q->set_pass(i.pass);
    q->set_cell(i.cell);
    q->set_message(i.message);
  }
  out.set_status(plan.status == planner::PlanStatus::kComplete ? v1::Plan::complete
                                                               : v1::Plan::incomplete);
  out.set_status_message(plan.status_message);
  if (plan.resumed) {
    const planner::Resumption& r = *plan.resumed;
    v1::Resumed* q = out.mutable_resumed();
    q->set_resumed_at_s(Canonical(r.resumed_at_s));
    q->set_first_pass(r.first_pass);
    q->mutable_start()->set_x_m(Canonical(r.start.x_m));
    q->mutable_start()->set_y_m(Canonical(r.start.y_m));
    q->mutable_start()->set_heading_rad(Canonical(r.start.heading_rad));
    q->mutable_logged()->Reserve(static_cast<int>(r.before.logged.size()));
    for (const planner::LoggedPose& p : r.before.logged) {
      v1::LoggedPose* l = q->add_logged();
      l->set_t_s(Canonical(p.t_s));
      l->set_x_m(Canonical(p.x_m));
      l->set_y_m(Canonical(p.y_m));
      l->set_heading_rad(Canonical(p.heading_rad));
      l->set_pass(p.pass);
      l->set_after_gap(p.after_gap);
    }
    for (const coverage::PolygonWithHoles& d : r.before.done) PolygonToMessage(d, q->add_done());
  }
  return out;
}

planner::Resumption ResumedFromMessage(const v1::Resumed& message) {
  planner::Resumption r;
  r.resumed_at_s = message.resumed_at_s();
  r.first_pass = message.first_pass();
  r.start.x_m = message.start().x_m();
  r.start.y_m = message.start().y_m();
  r.start.heading_rad = message.start().heading_rad();
  for (const v1::LoggedPose& p : message.logged())
    r.before.logged.push_back(
        {p.t_s(), p.x_m(), p.y_m(), p.heading_rad(), p.pass(), p.after_gap()});
  for (const v1::Polygon& d : message.done()) {
    coverage::PolygonWithHoles polygon;
    auto ring_of = [](const v1::Ring& ring) {
      coverage::Ring out;
      for (const v1::Point2& q : ring.points()) out.points.push_back({q.x_m(), q.y_m()});
      return out;
    };
    polygon.outer = ring_of(d.outer());
    for (const v1::Ring& h : d.holes()) polygon.holes.push_back(ring_of(h));
    r.before.done.push_back(std::move(polygon));
  }
  return r;
}

v1::Route RouteToMessage(const planner::Route& route) {
  v1::Route out;
  out.set_found(route.found);
  out.set_message(route.message);
  for (const coverage::Point2& p : route.waypoints) {
    v1::Point2* q = out.add_waypoints();
    q->set_x_m(p.x_m);
    q->set_y_m(p.y_m);
  }
  out.set_time_s(route.time_s);
  out.set_length_m(route.length_m);
  out.set_turn_rad(route.turn_rad);
  return out;
}

v1::SimulatedSample SampleToMessage(const dynamics::Sample& s) {
  v1::SimulatedSample out;
  out.set_t_s(s.t_s);
  out.set_x_m(s.state.x_m);
  out.set_y_m(s.state.y_m);
  out.set_heading_rad(s.state.heading_rad);
  out.set_theta1_rad(s.command.theta1_rad);
  out.set_theta2_rad(s.command.theta2_rad);
  out.set_omega1_radps(s.command.omega1_radps);
  out.set_omega2_radps(s.command.omega2_radps);
  out.set_u_mps(s.state.u_mps);
  out.set_w_mps(s.state.w_mps);
  out.set_omega_radps(s.state.omega_radps);
  return out;
}

v1::CalibrationReport ReportToMessage(const dynamics::Machine& start,
                                      const dynamics::CalibrationOptions& options,
                                      const dynamics::CalibrationResult& r) {
  v1::CalibrationReport out;
  out.set_status(dynamics::CalibrationStatusName(r.status));
  out.set_starting_profile(start.name);
  for (const dynamics::ParameterEstimate& e : r.estimates) {
    v1::ParameterEstimate* q = out.add_estimates();
    q->set_parameter(dynamics::FitParameterName(e.parameter));
    q->set_initial(e.initial);
    q->set_value(e.value);
    q->set_identifiable(e.identifiable);
    if (std::isfinite(e.std_error)) q->mutable_std_error()->set_value(e.std_error);
    if (std::isfinite(e.relative_std_error))
      q->mutable_relative_std_error()->set_value(e.relative_std_error);
    q->set_reason(e.reason);
  }
  for (const dynamics::RunFit& run : r.runs) {
    v1::RunFit* q = out.add_runs();
    q->set_source(run.source);
    q->set_samples(run.samples);
    q->set_windows(run.windows);
    q->set_position_rms_m(run.position_rms_m);
    q->set_heading_rms_rad(run.heading_rms_rad);
    q->set_outlier_samples(run.outlier_samples);
    q->set_inlier_position_rms_m(run.inlier_position_rms_m);
  }
  out.set_iterations(r.iterations);
  out.set_termination(r.termination);
  out.set_message(r.message);
  out.set_residual_std(r.residual_std);
  out.set_residual_count(r.residual_count);
  out.set_parameter_count(r.parameter_count);
  for (const dynamics::CalibrationStage& s : r.stages) {
    v1::CalibrationStage* q = out.add_stages();
    q->set_loss(s.loss);
    q->set_loss_scale(s.loss_scale);
    q->set_iterations(s.iterations);
    q->set_initial_cost(s.initial_cost);
    q->set_final_cost(s.final_cost);
    q->set_termination(s.termination);
  }
  v1::CalibrationSettings* o = out.mutable_options();
  for (dynamics::FitParameter p : options.fit) o->add_fit(dynamics::FitParameterName(p));
  o->set_window_s(options.window_s);
  o->set_first_pass_window_s(options.first_pass_window_s);
  o->set_max_step_s(options.max_step_s);
  o->set_position_sigma_m(options.position_sigma_m);
  o->set_heading_sigma_rad(options.heading_sigma_rad);
  o->set_robust_loss_scale(options.robust_loss_scale);
  o->set_robust_stages(options.robust_stages);
  o->set_max_relative_std_error(options.max_relative_std_error);
  o->set_max_iterations(options.max_iterations);
  return out;
}

v1::CoverageOutput CoverageToMessage(const coverage::Site& site, const dynamics::Machine& machine,
                                     const coverage::Footprint& footprint,
                                     const coverage::CoverageOptions& options,
                                     const coverage::CoveragePlan& plan) {
  v1::CoverageOutput out;
  out.set_site(site.name);
  out.set_machine(machine.name);
  v1::CoverageFootprint* f = out.mutable_footprint();
  f->set_disc_radius_m(footprint.disc_radius_m);
  f->set_half_spacing_m(footprint.half_spacing_m);
  f->set_reach_m(footprint.reach_m());
  f->set_swath_width_m(footprint.swath_width_m());
  f->set_gap_width_m(footprint.gap_width_m());
  coverage::LaneOptions lane_options;
  lane_options.overlap = options.overlap;
  v1::CoverageSettings* o = out.mutable_options();
  o->set_passes(options.passes);
  o->set_overlap(options.overlap);
  o->set_cross_passes(options.cross_passes);
  o->set_perimeter_runs(options.perimeter_runs);
  o->set_lane_spacing_m(coverage::LaneSpacing_m(footprint, lane_options));
  o->set_sweep_angle_rad(plan.passes.empty() ? 0.0 : plan.passes[0].sweep_angle_rad);
  o->set_sweep_angle_source(options.sweep_angle_rad ? "given" : "fewest lanes");

  double lane_length = 0.0, perimeter_length = 0.0;
  int link_count = 0;
  for (const coverage::PassPlan& pass : plan.passes) {
    v1::CoveragePass* p = out.add_passes();
    p->set_pass(pass.pass);
    p->set_sweep_angle_rad(pass.sweep_angle_rad);
    p->set_cell_count(static_cast<int>(pass.decomposition.cells.size()));
    p->set_lane_count(static_cast<int>(pass.lanes.size()));
    for (const coverage::Cell& cell : pass.decomposition.cells) {
      v1::CoverageCell* c = p->add_cells();
      c->set_id(cell.id);
      c->set_area_m2(cell.area_m2);
      for (int n : cell.neighbours) c->add_neighbours(n);
      RingToList(cell.boundary, c->mutable_polygon()->mutable_outer());
    }
    for (const coverage::Lane& lane : pass.lanes) {
      lane_length += lane.length_m();
      v1::CoverageLane* l = p->add_lanes();
      l->set_cell(lane.cell);
      PointToMessage(lane.start, l->mutable_start());
      PointToMessage(lane.end, l->mutable_end());
      l->set_length_m(Rounded(lane.length_m()));
    }
    for (const coverage::Link& link : pass.links) {
      v1::CoverageLink* l = p->add_links();
      l->set_cell(link.cell);
      l->set_after_lane(link.lane_before);
      PointToMessage(link.start, l->mutable_start());
      PointToMessage(link.end, l->mutable_end());
    }
    link_count += static_cast<int>(pass.links.size());
    for (const coverage::PerimeterRun& run : pass.perimeter_runs) {
      perimeter_length += run.length_m();
      v1::PerimeterRun* r = p->add_perimeter_runs();
      RingToList(run.path, r->mutable_path());
      r->set_length_m(Rounded(run.length_m()));
    }
  }
  for (const auto& band : plan.region.edge_bands) {
    v1::CoverageEdgeBand* b = out.add_edge_bands();
    b->set_area_m2(band.area_m2);
    CoveragePolygonToMessage(band.polygon, b->mutable_polygon());
  }
  v1::CoverageMetrics* m = out.mutable_metrics();
  m->set_pour_area_m2(plan.region.pour_area_m2);
  m->set_reachable_area_m2(plan.region.reachable_area_m2);
  m->set_edge_band_area_m2(plan.region.edge_band_area_m2);
  m->set_obstacle_area_m2(plan.region.obstacle_area_m2);
  m->set_cell_count(plan.cell_count());
  m->set_lane_count(plan.lane_count());
  m->set_link_count(link_count);
  m->set_lane_length_m(lane_length);
  m->set_perimeter_length_m(perimeter_length);
  RatioToMessage(plan.lane_coverage, m->mutable_lane_coverage_ratio());
  RatioToMessage(plan.lanes_only_coverage, m->mutable_lanes_only_coverage_ratio());
  for (const auto& polygon : plan.region.reachable)
    CoveragePolygonToMessage(polygon, out.add_reachable_region());
  for (const auto& polygon : plan.region.admissible_centres)
    CoveragePolygonToMessage(polygon, out.add_admissible_centres());
  if (plan.sweep_search) {
    v1::SweepSearch* search = out.mutable_sweep_search();
    search->set_best_sweep_angle_rad(plan.sweep_search->best_sweep_angle_rad);
    for (const auto& c : plan.sweep_search->candidates) {
      v1::SweepCandidate* q = search->add_candidates();
      q->set_sweep_angle_rad(c.sweep_angle_rad);
      q->set_altitude_m(c.altitude_m);
      q->set_lane_count(c.lane_count);
      q->set_cell_count(c.cell_count);
    }
  }
  return out;
}

}  // namespace trowel::server
