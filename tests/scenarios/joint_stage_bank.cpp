#include "joint_stage_bank.hpp"

#include "sotvsa/kernel/plugin.hpp"
#include "sotvsa/kernel/tracer.hpp"

namespace sotvsa::test {

void build_joint_stage(Graph& g, int joints, const std::string& trace_file) {
  PluginLoader::instance().load("std");
  PluginLoader::instance().load("vsa");
  Entity& ref = g.create("PulseTrain", "ref");
  ref.set_parameter("amplitude", 10.0);
  ref.set_parameter("period", 0.04);
  ref.set_parameter("start", 0.005);
  Tracer* tracer = trace_file.empty() ? nullptr : &g.add<Tracer>("tracer");
  for (int i = 0; i < joints; ++i) {
    const std::string n = "j" + std::to_string(i);
    const std::string model = i % 2 == 0 ? "AwAS" : "MACCEPA";
    Entity& sim = g.create("VsaSimulator", n + "_sim");
    Entity& mpc = g.create("VsaMpc", n + "_mpc");
    sim.set_parameter("model", model);
    mpc.set_parameter("model", model);
    g.plug(sim.signal("x"), mpc.signal("x"));
    g.plug(sim.signal("dq"), mpc.signal("dq"));
    g.plug(sim.signal("ddq"), mpc.signal("ddq"));
    g.plug(ref.signal("out"), mpc.signal("tau_ref"));
    g.plug(mpc.signal("motor_accel"), sim.signal("motor_accel"));
    g.add_sink(mpc.signal("motor_accel"));
    if (tracer) tracer->record(sim.signal("tau"));
  }
  if (tracer) tracer->open(trace_file);
}

}  // namespace sotvsa::test
