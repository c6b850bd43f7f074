// Choosing an actuator model by name, for the entities' `model` parameter.
#pragma once

#include "vsa/math/actuator_model.hpp"

#include <memory>
#include <string>
#include <vector>

namespace sotvsa::vsa {

// "AwAS", "MACCEPA" or "SEA"; throws sotvsa::Error listing them for anything else.
std::unique_ptr<ActuatorModel> make_actuator_model(const std::string& name);

// One model per space-separated name of a `models` parameter (the robot's joints in
// order), for the entity `entity` of class `kind`: throws sotvsa::Error for an unknown
// name, for no name at all, and, if `joints` > 0, for another number of joints than that
// (an entity's per-joint signals cannot be removed once created).
std::vector<std::unique_ptr<ActuatorModel>> make_actuator_models(const std::string& names, const std::string& entity,
                                                                 const std::string& kind, int joints);

// Set a model parameter, turning the model's std::invalid_argument into a sotvsa::Error
// that names the entity.
void set_model_parameter(ActuatorModel& model, const std::string& entity, const std::string& name, double value);

}  // namespace sotvsa::vsa
