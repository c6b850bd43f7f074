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

// The torque the spring carries at deflection d > 0 as a function of its stiffness at zero
// deflection K0 = K(0, x2): offset + slope K0 over the stiffness coordinate's range. The
// compliance stage's exact torque bound K0 >= (|tau| - offset) / slope (docs/compliance.md
// sec. 12): at it the spring carries |tau| at exactly d, where the linear K0 >= |tau| / d
// is too soft on AwAS (offset 0, slope sin(2 d) / 2 < d) and on MACCEPA above
// K0 = offset / (d - slope). Fitted through the ends of x2's range and checked at its
// middle: the AwAS, MACCEPA and SEA maps are affine in K0 there (throws
// std::invalid_argument naming the model for one that is not). A K0 that x2 does not move
// (SEA) gives offset 0, slope tau(d) / K0.
struct TorqueAtDeflection {
  double offset, slope;  // [N m], [N m / (N m/rad)]
};
TorqueAtDeflection torque_at_deflection(const vsa::ActuatorModel& model, double d);

// "AwAS", "MACCEPA" or "SEA" with their default parameters; throws std::invalid_argument
// naming the valid ones.
std::unique_ptr<vsa::ActuatorModel> default_actuator_model(const std::string& name);

}  // namespace sotvsa::compliance
