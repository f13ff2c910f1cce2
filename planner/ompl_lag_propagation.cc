// The lag model as an ompl::control::StatePropagator, and the PathControl of a held-command
// schedule (lag_propagation.h). All OMPL control-layer code of the planner is here.
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/control/PathControl.h>
#include <ompl/control/SpaceInformation.h>
#include <ompl/control/StatePropagator.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

#include "dynamics/steady_state.h"
#include "planner/lag_propagation.h"

namespace trowel::planner {
namespace {

namespace ob = ompl::base;
namespace oc = ompl::control;

// State layout: x_m, y_m, heading_rad (not wrapped, as in the simulator), u_mps, w_mps,
// omega_radps. Control layout: theta1_rad, theta2_rad, omega1_radps, omega2_radps.
constexpr unsigned kStateDimension = 6;
constexpr unsigned kControlDimension = 4;

dynamics::State StateOf(const ob::State* s) {
  const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  return {v[0], v[1], v[2], v[3], v[4], v[5]};
}

void SetState(ob::State* s, const dynamics::State& x) {
  double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  v[0] = x.x_m;
  v[1] = x.y_m;
  v[2] = x.heading_rad;
  v[3] = x.u_mps;
  v[4] = x.w_mps;
  v[5] = x.omega_radps;
}

dynamics::DiscCommand CommandOf(const oc::Control* c) {
  const double* v = c->as<oc::RealVectorControlSpace::ControlType>()->values;
  return {v[0], v[1], v[2], v[3]};
}

void SetCommand(oc::Control* c, const dynamics::DiscCommand& command) {
  double* v = c->as<oc::RealVectorControlSpace::ControlType>()->values;
  v[0] = command.theta1_rad;
  v[1] = command.theta2_rad;
  v[2] = command.omega1_radps;
  v[3] = command.omega2_radps;
}

// Advances the six-state rigid-body model under a held command with the simulator's stepping.
class LagModelPropagator : public oc::StatePropagator {
 public:
  LagModelPropagator(oc::SpaceInformation* si, const dynamics::Machine& machine, double step_s)
      : oc::StatePropagator(si), machine_(machine), step_s_(step_s) {}

  void propagate(const ob::State* state, const oc::Control* control, double duration,
                 ob::State* result) const override {
    SetState(result,
             dynamics::Propagate(machine_, StateOf(state), CommandOf(control), duration, step_s_));
  }

  bool canPropagateBackward() const override { return false; }

 private:
  const dynamics::Machine& machine_;
  double step_s_;
};

std::shared_ptr<oc::SpaceInformation> MakeControlSpace(const dynamics::Machine& machine,
                                                       double step_s) {
  auto space = std::make_shared<ob::RealVectorStateSpace>(kStateDimension);
  // Bounds only matter to samplers; a route never leaves ±10 km or spins faster than 100 rad/s.
  ob::RealVectorBounds state_bounds(kStateDimension);
  state_bounds.setLow(-1e4);
  state_bounds.setHigh(1e4);
  for (unsigned k = 3; k < kStateDimension; ++k) {
    state_bounds.setLow(k, -100.0);
    state_bounds.setHigh(k, 100.0);
  }
  space->setBounds(state_bounds);

  auto controls = std::make_shared<oc::RealVectorControlSpace>(space, kControlDimension);
  ob::RealVectorBounds control_bounds(kControlDimension);
  const double spin =
      std::max(std::fabs(machine.disc_speed_radps[0]), std::fabs(machine.disc_speed_radps[1]));
  for (unsigned k = 0; k < 2; ++k) {
    control_bounds.setLow(k, -machine.tilt_limit_rad);
    control_bounds.setHigh(k, machine.tilt_limit_rad);
    control_bounds.setLow(k + 2, -2.0 * spin);
    control_bounds.setHigh(k + 2, 2.0 * spin);
  }
  controls->setBounds(control_bounds);

  auto si = std::make_shared<oc::SpaceInformation>(space, controls);
  si->setStateValidityChecker([](const ob::State*) { return true; });
  // Raw pointer: the propagator lives in si.
  si->setStatePropagator(std::make_shared<LagModelPropagator>(si.get(), machine, step_s));
  si->setPropagationStepSize(step_s);
  si->setMinMaxControlDuration(1, 100000);
  si->setup();
  return si;
}

}  // namespace

std::vector<dynamics::Sample> PropagateLagModel(const dynamics::Machine& machine,
                                                const dynamics::State& start,
                                                const std::vector<dynamics::HeldCommand>& schedule,
                                                double step_s) {
  std::string error;
  dynamics::SimulationOptions options;
  options.step_s = step_s;
  if (!options.IsValid(&error)) throw std::invalid_argument("simulation options: " + error);
  if (!dynamics::ValidateSchedule(machine, schedule, &error)) throw std::invalid_argument(error);
  static std::once_flag quiet;
  std::call_once(quiet, [] { ompl::msg::setLogLevel(ompl::msg::LOG_WARN); });

  const auto si = MakeControlSpace(machine, step_s);
  oc::PathControl path(si);
  ob::State* state = si->allocState();
  ob::State* next = si->allocState();
  oc::Control* control = si->allocControl();
  SetState(state, start);
  path.append(state);
  for (const dynamics::HeldCommand& held : schedule) {
    if (held.duration_s == 0.0) continue;  // the simulator records no boundary for it either
    SetCommand(control, held.command);
    si->getStatePropagator()->propagate(state, control, held.duration_s, next);
    path.append(next, control, held.duration_s);
    std::swap(state, next);
  }
  si->freeState(state);
  si->freeState(next);
  si->freeControl(control);

  std::vector<dynamics::Sample> samples;
  const auto& states = path.getStates();
  const auto& path_controls = path.getControls();
  const auto& durations = path.getControlDurations();
  double t = 0.0;
  for (size_t k = 0; k < states.size(); ++k) {
    dynamics::Sample s;
    if (k > 0) t += durations[k - 1];
    s.t_s = t;
    s.state = StateOf(states[k]);
    // The command in force from this state on; at the last state, the last command.
    if (k < path_controls.size())
      s.command = CommandOf(path_controls[k]);
    else if (!path_controls.empty())
      s.command = CommandOf(path_controls.back());
    else
      s.command = dynamics::IdleCommand(machine);
    samples.push_back(s);
  }
  return samples;
}

}  // namespace trowel::planner
