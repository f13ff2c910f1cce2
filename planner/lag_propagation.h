// Time-parameterising a route with the lag model, through OMPL's control layer.
//
// A stop-turn-go route (routes.h) becomes motion once it is a schedule of held disc commands:
// rest-to-rest rotations and lines, each held for a duration worked out from the lag model
// (plan assembly does that). This plays such a schedule with the full six-state rigid-body
// model (dynamics/simulator.h) as an ompl::control::StatePropagator, and builds the resulting
// time-parameterised ompl::control::PathControl: the state at the start and at the end of every
// held command. The propagator integrates each command from the state at its start with the
// simulator's own stepping (dynamics::Propagate), so the states equal, bit for bit, the segment
// boundary samples of dynamics::Simulate: OMPL adds the framework (paths, control spaces, and a
// propagator that OMPL's control planners could use), not a second integrator.
#pragma once

#include <vector>

#include "dynamics/machine.h"
#include "dynamics/simulator.h"

namespace trowel::planner {

// The machine's states at t = 0 and at the end of each held command of `schedule` played from
// `start`, each with the command in force from it on (at the last: the last command), as in
// dynamics::Simulate; a command held for zero seconds adds no state (the simulator records none).
// step_s is the RK4 step (dynamics::SimulationOptions::step_s).
// @throws std::invalid_argument when dynamics::Simulate would (non-positive step, a negative or
//         non-finite duration, a command failing dynamics::ValidateCommand), with its message.
std::vector<dynamics::Sample> PropagateLagModel(const dynamics::Machine& machine,
                                                const dynamics::State& start,
                                                const std::vector<dynamics::HeldCommand>& schedule,
                                                double step_s = 0.01);

}  // namespace trowel::planner
