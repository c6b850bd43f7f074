// What stiffness a VSA holds inside its MPC's barrier margins, and how far its spring may
// deflect there: the compliance stage's reachable joint bounds (issue 16 item 2).
//
// What it is for: the MPC's barrier (vsa/math/vsa_problem.hpp) is zero only inside
// [min + eps, max - eps] of each spring coordinate, eps = barrier_margin (max - min). A K*
// at the mechanical bound (K(0, x2_max)) puts the stiffness coordinate into the barrier,
// which the MPC never lets the spring reach (the jump's AwAS legs asked 2000 N m/rad and
// peaked at 1905). So the compliance stage's box is what the stiffness coordinate spans
// inside the margins, at zero deflection, and the deflection limit is the deflection's
// free zone: a spring carrying tau needs K >= |tau| / deflection_max (linear spring).
//
// The one idea: the margins are the MPC's own (VsaProblem::margins() from the model and
// the margin fraction), so the bounds follow the actuator model and the MPC's tuning.
#pragma once

#include "vsa/math/actuator_model.hpp"

#include <memory>
#include <string>
#include <vector>

namespace sotvsa::compliance {

struct HeldStiffness {
  double K_min, K_max;    // K(0, x2) over the stiffness coordinate's free zone [N m/rad]
  double deflection_max;  // the deflection's free zone, min(x1_free_max, -x1_free_min) [rad]
};

// barrier_margin < 0: the MPC's default (vsa::VsaCostWeights::barrier_margin).
HeldStiffness held_stiffness(const vsa::ActuatorModel& model, double barrier_margin = -1);

// "AwAS", "MACCEPA" or "SEA" with their default parameters; throws std::invalid_argument
// naming the valid ones.
std::unique_ptr<vsa::ActuatorModel> default_actuator_model(const std::string& name);

}  // namespace sotvsa::compliance
