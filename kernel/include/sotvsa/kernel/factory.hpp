// The entity factory: the one registry shared by all graphs of a process.
//
// Plugins add their classes here when loaded; Graph::create(class, name) builds one.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace sotvsa {

class Entity;
class Graph;

struct EntityClass {
  std::string name;
  std::string doc;
  std::string plugin;  // which plugin registered it ("kernel" for built-ins)
  std::function<std::unique_ptr<Entity>(Graph&, const std::string&)> make;
};

class EntityFactory {
public:
  static EntityFactory& instance();

  // Registering the same class name twice is an error that names both plugins.
  void add(EntityClass entity_class);
  template <class E>
  void add(const std::string& name, const std::string& doc) {
    add(EntityClass{name, doc, current_plugin_,
                    [](Graph& g, const std::string& n) { return std::unique_ptr<Entity>(new E(g, n)); }});
  }

  const EntityClass* find(const std::string& name) const;
  const EntityClass& get(const std::string& name) const;  // throws, suggesting plugins
  std::vector<const EntityClass*> classes() const;

  // The plugin loader sets this while a plugin registers its classes.
  void set_current_plugin(std::string plugin) { current_plugin_ = std::move(plugin); }

private:
  EntityFactory();
  std::vector<EntityClass> classes_;
  std::string current_plugin_ = "kernel";
};

}  // namespace sotvsa
