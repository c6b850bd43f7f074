// Choosing an actuator model by name, for the entities' `model` parameter.
#pragma once

#include "vsa/math/actuator_model.hpp"

#include <memory>
#include <string>

namespace sotvsa::vsa {

// "AwAS", "MACCEPA" or "SEA"; throws sotvsa::Error listing them for anything else.
std::unique_ptr<ActuatorModel> make_actuator_model(const std::string& name);

// Set a model parameter, turning the model's std::invalid_argument into a sotvsa::Error
// that names the entity.
void set_model_parameter(ActuatorModel& model, const std::string& entity, const std::string& name, double value);

}  // namespace sotvsa::vsa
