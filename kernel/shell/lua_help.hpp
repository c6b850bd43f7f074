// The text of help(...): the API overview, an entity, a signal, a class or a function.
#pragma once

#include <string>

namespace sotvsa {
class Entity;
class Graph;
class SignalBase;
namespace lua {
std::string general_help();
std::string entity_help(const Entity& entity);
std::string signal_help(const SignalBase& signal);
std::string name_help(const Graph& graph, const std::string& name);  // entity, class or function
}  // namespace lua
}  // namespace sotvsa
