// Joint-limit avoidance as acceleration bounds: the accelerations a stage that holds them
// for one period dt may ask of a joint without ever leaving [q_min, q_max], given that the
// joint can brake at most a_max (docs/hqp.md sec. 6.10).
//
// One idea: a bound on the next position alone lets the joint arrive at its limit too
// fast to stop there; the next state must be safe: inside, and either moving away or
// able to stop before the limit with |qdd| <= a_max. With d ahead at speed s toward the
// limit, x held for dt gives d1 = d - s dt - x dt^2 / 2 and s1 = s + x dt; the largest safe
// x is the larger of
//   - min(2 (d - s dt) / dt^2, -s / dt): d1 >= 0 and s1 <= 0 (it turns back in the period);
//   - the larger root of s1^2 = 2 a_max d1 (it can still stop), where that root exists;
// (after Del Prete, "Joint position and velocity bounds in discrete-time acceleration/
// torque control of robot manipulators", IEEE RA-L 2018). Braking at a_max keeps a safe
// state safe, so the bounds never ask more than -a_max of a joint that started safe; one
// that did not (a push, a start outside) gets -a_max, the hardest brake, and the stage's
// least-violation mode does what it can. Mirrored for q_min.
//   JointLimitBounds b;  b.q_min = ...; b.q_max = ...; b.a_max = ...; b.dt = 1e-3;
//   b.compute(q, v, lower, upper);   // lower <= qdd <= upper, per joint
#pragma once

#include <Eigen/Core>

namespace sotvsa::sot {

struct JointLimitBounds {
  Eigen::VectorXd q_min, q_max;  // the limits [rad] (n; +-inf: none)
  Eigen::VectorXd a_max;         // the braking acceleration each joint can count on [rad/s^2], > 0
  double dt = 1e-3;              // how long the stage holds an acceleration [s]

  // lower, upper (n): the acceleration bounds at the state (q, v). No allocation.
  void compute(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v,
               Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const;
};

// The bound toward one limit at distance d >= 0 ahead, approached at speed s (> 0 toward
// it), for one period dt and braking a_max: the largest acceleration toward the limit.
double acceleration_toward_limit(double d, double s, double a_max, double dt);

}  // namespace sotvsa::sot
