// Shared test fixtures: the HRP-2-sized humanoid (scripts/models/hrp2_vsa.urdf) in its
// half-sitting posture, a simulator of it, and a joint PD that holds a posture.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Core>

#include "dynamics/math/crba.hpp"
#include "dynamics/math/data.hpp"
#include "dynamics/math/urdf.hpp"
#include "simulation/math/whole_body_simulator.hpp"

namespace sotvsa::simulation::test {

inline std::string humanoid_path() { return SOTVSA_SOURCE_DIR "/scripts/models/hrp2_vsa.urdf"; }

inline dynamics::Model humanoid_model() { return dynamics::load_urdf(humanoid_path(), dynamics::RootJoint::free_flyer); }

// Half-sitting, root at the posture's height plus `lift`: the sole corners are then at
// z = lift (robot.md: the half-sitting waist height puts the soles on z = 0).
inline Eigen::VectorXd half_sitting(const dynamics::Model& m, double lift = 0.0) {
  Eigen::VectorXd q = dynamics::load_urdf_posture(humanoid_path(), m, "half_sitting");
  q[2] += lift;
  return q;
}

inline WholeBodySimulator humanoid_simulator(SimulatorSettings settings = {}) {
  dynamics::Model m = humanoid_model();
  auto feet = sole_corner_feet(m, {"r_sole", "l_sole"});
  return WholeBodySimulator(std::move(m), std::move(feet), settings);
}

// A joint PD tau = Kp (q_ref - q) - Kd q', gains per joint class: legs and chest stiff
// (3000 N m/rad: the ankles must hold the whole body as an inverted pendulum, m g l ~
// 430 N m/rad for the two), arms 300, head 100, wrists and hands 30.
// The PD is explicit (evaluated once per 0.1 ms step from the state), so its damping is
// bounded by h Kd / I_eff < 2, I_eff the joint's effective inertia (at most M_jj, the
// joint's own distal inertia at half-sitting). Light joints get 0.7 of critical damping
// for M_jj. Legs and chest need more to damp the ~1.3 Hz whole-body sway of standing
// (at 0.7 of critical for M_jj it decays by only 30 % a cycle): Kd = max(80, 0.1 M_jj / h),
// a tenth of the limit (0.25 diverges: the coupled hip and chest inertias are smaller than
// M_jj), and 80 N m s/rad at the ankles (h Kd / M_jj = 0.64; 150 diverges).
struct JointPd {
  Eigen::VectorXd q_ref, kp, kd;

  JointPd(const WholeBodySimulator& sim, const Eigen::VectorXd& q_posture) {
    const dynamics::Model& m = sim.model();
    const int na = sim.na();
    const double h = sim.settings().dt;
    q_ref.resize(na);
    kp.resize(na);
    kd.resize(na);
    dynamics::Data d(m);
    dynamics::crba(m, d, q_posture);
    for (int a = 0; a < na; ++a) {
      const int k = sim.actuated_dofs()[a];
      const dynamics::Body& b = m.bodies[m.dof_body[k]];
      q_ref[a] = q_posture[b.idx_q];
      const std::string& j = b.joint_name;
      auto has = [&](const char* s) { return j.find(s) != std::string::npos; };
      double gain = 3000.0;
      if (has("head")) gain = 100.0;
      if (has("shoulder") || has("elbow")) gain = 300.0;
      if (has("wrist") || has("hand")) gain = 30.0;
      kp[a] = gain;
      kd[a] = gain == 3000.0 ? std::max(80.0, 0.1 * d.M(k, k) / h) : 2.0 * 0.7 * std::sqrt(gain * d.M(k, k));
    }
  }
  // tau from the joint state (no allocation: tau and the work vectors are sized already).
  void torques(const WholeBodySimulator& sim, Eigen::VectorXd& jq, Eigen::VectorXd& jv, Eigen::VectorXd& tau) const {
    sim.joint_positions(jq);
    sim.joint_velocities(jv);
    tau = kp.cwiseProduct(q_ref - jq) - kd.cwiseProduct(jv);
  }
};

}  // namespace sotvsa::simulation::test
