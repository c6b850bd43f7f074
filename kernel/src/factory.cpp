#include "sotvsa/kernel/factory.hpp"

#include "sotvsa/kernel/error.hpp"
#include "sotvsa/kernel/tracer.hpp"

#include "named.hpp"

namespace sotvsa {

namespace {
const std::string& class_name(const EntityClass& c) { return c.name; }
}  // namespace

EntityFactory& EntityFactory::instance() {
  static EntityFactory factory;
  return factory;
}

EntityFactory::EntityFactory() {
  add<Tracer>("Tracer", "records signals each tick and writes them to a CSV file");
}

void EntityFactory::add(EntityClass entity_class) {
  if (const EntityClass* existing = find(entity_class.name))
    throw Error("entity class '" + entity_class.name + "' is registered twice", "plugin " + entity_class.plugin,
                "it already comes from plugin '" + existing->plugin + "': rename one of them");
  classes_.push_back(std::move(entity_class));
}

const EntityClass* EntityFactory::find(const std::string& name) const {
  return detail::find_named(classes_, name, class_name);
}

const EntityClass& EntityFactory::get(const std::string& name) const {
  if (const EntityClass* c = find(name)) return *c;
  throw Error("unknown entity class '" + name + "'", "factory",
              "known classes: " + detail::list_names(classes_, class_name) +
                  "; load the plugin that provides it first, e.g. load_plugin(\"std\")");
}

std::vector<const EntityClass*> EntityFactory::classes() const {
  std::vector<const EntityClass*> out;
  for (const auto& c : classes_) out.push_back(&c);
  return out;
}

}  // namespace sotvsa
