// A graph of one RobotDynamics entity, "robot", and a typed read of its signals: what the
// entity's tests share (tests/dynamics/test_dynamics_entity.cpp, its model options;
// tests/scenarios/test_robot_dynamics_entity.cpp, its signals against the math layer).
#pragma once

#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include <string>
#include <variant>

namespace sotvsa::dynamics::test {

// The robot of the project's scenarios.
inline const std::string kHrp2Urdf = std::string(SOTVSA_SOURCE_DIR) + "/scripts/models/hrp2_vsa.urdf";

struct RobotDynamicsGraph {
  sotvsa::Graph g;
  sotvsa::Entity* e = nullptr;
  // urdf empty: no model loaded yet (the test sets the parameters that come before it).
  explicit RobotDynamicsGraph(const std::string& urdf = "") {
    sotvsa::PluginLoader::instance().load("dynamics");
    e = &g.create("RobotDynamics", "robot");
    if (!urdf.empty()) e->set_parameter("urdf", sotvsa::Value(urdf));
  }
  template <class T>
  T read(const std::string& s, sotvsa::Tick t) {
    return std::get<T>(g.signal("robot." + s).value_at(t));
  }
};

}  // namespace sotvsa::dynamics::test
