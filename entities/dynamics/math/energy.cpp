#include "dynamics/math/energy.hpp"

namespace sotvsa::dynamics {

double kinetic_energy(const Model& model, Data& data, const ConstVec& q, const ConstVec& v) {
  forward_kinematics(model, data, q, v);
  double T = 0.0;
  for (int i = 1; i < model.nbodies(); ++i) T += model.bodies[i].inertia.kinetic_energy(data.v[i]);
  T += 0.5 * (model.armature.array() * v.array().square()).sum();  // the rotors
  return data.kinetic_energy = T;
}

double potential_energy(const Model& model, Data& data, const ConstVec& q) {
  forward_kinematics(model, data, q);
  double U = 0.0;
  for (int i = 1; i < model.nbodies(); ++i) {
    const Inertia& I = model.bodies[i].inertia;
    U -= model.gravity.dot(data.oMi[i].R * I.h + I.m * data.oMi[i].p);
  }
  return data.potential_energy = U;
}

}  // namespace sotvsa::dynamics
