// Simulated plant of one VSA joint: the two motors behind their acceleration loops, the
// spring of an ActuatorModel, and a link (inertia, viscous damping, external torque).
//
// One idea: the motors are integrated exactly (piecewise-constant acceleration within
// each sub-step, clipped by the acceleration limit, then by the rate limit with the
// exact switching instant), so that while no limit is active the spring coordinates move
// exactly as the MPC's double-integrator model predicts, except for the link's own
// motion x1 = theta1 - q. The link
//     I_L q'' = tau(theta1 - q, x2) - b_L q' + tau_ext
// is integrated by semi-implicit (symplectic) Euler over `substeps` sub-steps per tick:
// its fastest mode is sqrt(K_max / I_L) (AwAS at r = 0.1 m: sqrt(2000 / 0.45) = 67 rad/s),
// so omega h = 67 * 1e-4 / 4 = 1.7e-3 per sub-step: stable by a factor of ~1000 and
// accurate to O((omega h)^2) in amplitude per period; RK4 would buy accuracy the
// comparison with the paper does not need and complicate the limit handling.
//
// x2 has hard end stops (the ball screw / cable cannot go past them): position clamped,
// velocity zeroed. x1 past its limit is flagged, not stopped (the spring law is still
// defined; a test asserts it never happens).
#pragma once

#include "vsa/math/actuator_model.hpp"

#include <Eigen/Core>

namespace sotvsa::vsa {

struct LinkParameters {
  double inertia = 0.45;   // I_L [kg m^2] (5 kg at 0.3 m)
  double damping = 1.0;    // b_L [N m s / rad]
};

struct PlantState {
  double theta1 = 0.0, theta1_rate = 0.0;  // equilibrium motor [rad], [rad/s]
  double x2 = 0.0, x2_rate = 0.0;          // stiffness motor [m], [m/s]
  double q = 0.0, q_rate = 0.0;            // link [rad], [rad/s]
};

struct PlantOutput {
  Eigen::Vector4d spring_state = Eigen::Vector4d::Zero();  // (x1, x2, x1', x2')
  double torque = 0.0;
  double stiffness = 0.0;
  double q = 0.0, q_rate = 0.0;
  double q_accel = 0.0;          // link acceleration at the end of the tick
  bool motor_saturated = false;  // an acceleration or rate limit clipped a command
  bool limit_violated = false;   // x1 outside its limits or x2 on an end stop
};

class ActuatorPlant {
 public:
  ActuatorPlant(const ActuatorModel& model, double dt, int substeps = 4,
                LinkParameters link = LinkParameters{});

  // Start at rest with the given spring configuration and link position.
  void reset(double x1, double x2, double q = 0.0);
  void set_state(const PlantState& state);

  // Advance one tick of dt. motor_accel = (theta1'', x2'') references; external torque on
  // the link. Allocates nothing, throws nothing; non-finite commands are treated as 0.
  const PlantOutput& step(const Eigen::Vector2d& motor_accel, double external_torque);

  const PlantState& state() const { return state_; }
  const PlantOutput& output() const { return output_; }
  const ActuatorModel& model() const { return *model_; }
  double dt() const { return dt_; }
  const LinkParameters& link() const { return link_; }
  void set_link(const LinkParameters& link) { link_ = link; }
  void set_substeps(int n) { substeps_ = n < 1 ? 1 : n; }

 private:
  void refresh_output(double external_torque);

  const ActuatorModel* model_;
  double dt_;
  int substeps_;
  LinkParameters link_;
  PlantState state_;
  PlantOutput output_;
};

// Exact integration of a motor over h under constant acceleration a (already clipped),
// with the rate saturating at +-rate_max at the exact instant. Returns true if the rate
// limit was reached. Exposed for tests.
bool integrate_motor(double& position, double& rate, double accel, double h, double rate_max);

}  // namespace sotvsa::vsa
