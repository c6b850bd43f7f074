#include "actuator_choice.hpp"

#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/sea_model.hpp"

#include "sotvsa/kernel/error.hpp"

#include <sstream>
#include <stdexcept>

namespace sotvsa::vsa {

std::unique_ptr<ActuatorModel> make_actuator_model(const std::string& name) {
  if (name == "AwAS") return std::make_unique<AwasModel>();
  if (name == "MACCEPA") return std::make_unique<MaccepaModel>();
  if (name == "SEA") return std::make_unique<SeaModel>();
  throw Error("unknown actuator model '" + name + "'", "model", "choose \"AwAS\", \"MACCEPA\" or \"SEA\"");
}

std::vector<std::unique_ptr<ActuatorModel>> make_actuator_models(const std::string& names, const std::string& entity,
                                                                 const std::string& kind, int joints) {
  std::vector<std::unique_ptr<ActuatorModel>> models;
  std::istringstream in(names);
  for (std::string w; in >> w;) models.push_back(make_actuator_model(w));
  const int n = static_cast<int>(models.size());
  if (n == 0) throw Error("no actuator model given", entity + ".models", "give one name per joint, e.g. \"AwAS AwAS\"");
  if (joints > 0 && n != joints)
    throw Error("the " + kind + " has " + std::to_string(joints) + " joints, the new models " + std::to_string(n),
                entity + ".models", "keep the number of joints, or create a new " + kind);
  return models;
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
