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
  v1::Machine copy = message;
  if (!copy.has_yaw_inertia_kg_m2())
    copy.mutable_yaw_inertia_kg_m2()->set_null_value(google::protobuf::NULL_VALUE);
  // The profile reader checks every key and names the faulty one, as for a file.
  return cli::ParseMachine(ToJson(copy, false), source);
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
  if (m.has_seed()) o.seed = m.seed().value();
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
  options->mutable_seed()->set_value(o.seed);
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
  return out;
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
  return out;
}

}  // namespace trowel::server
