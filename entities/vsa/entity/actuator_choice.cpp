#include "actuator_choice.hpp"

#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/sea_model.hpp"

#include "sotvsa/kernel/error.hpp"

#include <stdexcept>

namespace sotvsa::vsa {

std::unique_ptr<ActuatorModel> make_actuator_model(const std::string& name) {
  if (name == "AwAS") return std::make_unique<AwasModel>();
  if (name == "MACCEPA") return std::make_unique<MaccepaModel>();
  if (name == "SEA") return std::make_unique<SeaModel>();
  throw Error("unknown actuator model '" + name + "'", "model", "choose \"AwAS\", \"MACCEPA\" or \"SEA\"");
}

void set_model_parameter(ActuatorModel& model, const std::string& entity, const std::string& name, double value) {
  try {
    model.set_parameter(name, value);
  } catch (const std::invalid_argument& e) {
    throw Error(e.what(), entity + ":model_parameter", "the parameters of " + std::string(model.name()) + " are " +
                                                           model.parameter_names());
  }
}

}  // namespace sotvsa::vsa
