// What stiffness a VSA can be asked for: the range its stiffness coordinate x2 spans at
// zero deflection, and the check of a K_ref a user sets against it. A K_ref outside the
// range is unreachable, and the MPC chasing it drives the spring to a bound (a K_ref of
// 0 or -100 took the joint's torque to 0): it is refused with the joint, the value and
// the range. NaN stays valid: it means "free stiffness".
#pragma once

#include "vsa/math/actuator_model.hpp"

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace sotvsa::vsa {

struct StiffnessRange {
  double min, max;  // [N m/rad]
};

// K(0, x2) over x2 in [x2_min, x2_max], sampled (the models are monotonic in x2, the
// samples make no such assumption).
StiffnessRange stiffness_range(const ActuatorModel& model);

// Throws sotvsa::Error naming `input` (e.g. "bank.K_ref"), each joint asked for a
// stiffness outside its model's range, the value and the range; NaN passes.
void check_stiffness_references(const Eigen::VectorXd& K, const std::vector<const ActuatorModel*>& models,
                                const std::string& input);

}  // namespace sotvsa::vsa
