// Free fall: the humanoid in the air (no contact point given to the simulator) obeys the
// conservation laws of a free-floating system, to the accuracy of the integrator:
//  - the CoM accelerates with g whatever the joints do;
//  - the angular momentum about the CoM is constant, with zero or random joint torques
//    (internal forces), and the linear momentum changes by m g t only;
//  - with zero torques and no damping the energy T + U is constant.
// The stepper is first order (semi-implicit Euler): each error must halve with dt. Rather
// than bounds tuned to pass, each check runs the same 0.2 s flight at dt = 2e-4 and 1e-4
// and requires the error ratio of a first-order method (1.6 to 2.5) and, at the 10 kHz
// default, an error small against the quantity's scale.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "dynamics/math/centroidal.hpp"
#include "humanoid.hpp"

namespace sotvsa::simulation::test {
namespace {

struct FlightErrors {
  double com_velocity = 0;   // max |vcom(t) - vcom(0) - g t|       [m/s]
  double com_position = 0;   // max |c(t) - c0 - v0 t - g t^2 / 2|  [m]
  double linear = 0;         // max |p(t) - p0 - m g t|             [kg m/s]
  double angular = 0;        // max |L(t) - L0|, about the CoM      [kg m^2/s]
  double energy = 0;         // max |E(t) - E0|                     [J]
  double angular_scale = 0;  // |L0|
  double kinetic = 0;        // T(0)
  double top_speed = 0;      // max |v|_inf over the flight
  // max over the flight of sum_k |Ag_ang,k| |v_k|: the angular momentum the dofs would
  // carry if their contributions did not cancel (the scale of the limbs' own momenta).
  double angular_gross = 0;
};

// 0.2 s of flight from a random state, with joint torques
//   tau_j = acceleration / (M^-1)_jj(q0) * sin(w_j t + phi_j)
// (scaled by each joint's effective inertia, so that the 0.2 kg hands and the legs move
// alike).
FlightErrors fly(double dt, double acceleration) {
  dynamics::Model m = humanoid_model();
  SimulatorSettings settings;
  settings.dt = dt;
  WholeBodySimulator sim(std::move(m), {}, settings);  // no contact point: nothing to touch
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd q = half_sitting(sim.model(), 1.0), v(sim.nv());
  for (int k = 0; k < sim.nv(); ++k) v[k] = u(rng);  // 1 rad/s, 1 m/s scale
  sim.set_state(q, v);
  Eigen::VectorXd w(sim.na()), phi(sim.na()), tau(sim.na());
  Eigen::VectorXd amplitude(sim.na());
  dynamics::Data d(sim.model());
  dynamics::crba(sim.model(), d, q);
  const Eigen::MatrixXd Minv = d.M.inverse();
  for (int a = 0; a < sim.na(); ++a) {
    w[a] = 10.0 + 20.0 * std::abs(u(rng));
    phi[a] = 3.0 * u(rng);
    const int k = sim.actuated_dofs()[a];
    amplitude[a] = acceleration / Minv(k, k);
  }
  const double mass = sim.model().total_mass;
  const Eigen::Vector3d g = sim.model().gravity;
  const SimulationMonitors m0 = sim.monitors();
  FlightErrors e;
  e.angular_scale = m0.angular_momentum.norm();
  e.kinetic = m0.kinetic_energy;
  const int steps = static_cast<int>(std::lround(0.2 / dt));
  for (int s = 1; s <= steps; ++s) {
    const double t0 = (s - 1) * dt;
    for (int a = 0; a < sim.na(); ++a) tau[a] = amplitude[a] * std::sin(w[a] * t0 + phi[a]);
    sim.step(tau);
    const double t = s * dt;
    const SimulationMonitors& mt = sim.monitors();
    e.com_velocity = std::max(e.com_velocity, (mt.com_velocity - m0.com_velocity - g * t).norm());
    e.com_position =
        std::max(e.com_position, (mt.com - m0.com - m0.com_velocity * t - 0.5 * g * t * t).norm());
    e.linear = std::max(e.linear, (mt.linear_momentum - m0.linear_momentum - mass * g * t).norm());
    e.angular = std::max(e.angular, (mt.angular_momentum - m0.angular_momentum).norm());
    e.energy = std::max(e.energy, std::abs(mt.total_energy() - m0.total_energy()));
    e.top_speed = std::max(e.top_speed, sim.v().lpNorm<Eigen::Infinity>());
    if (s % 10 == 0) {
      dynamics::centroidal_momentum_matrix(sim.model(), d, sim.q(), sim.v());
      double gross = 0;
      for (int k = 0; k < sim.nv(); ++k) gross += d.Ag.col(k).tail<3>().norm() * std::abs(sim.v()[k]);
      e.angular_gross = std::max(e.angular_gross, gross);
    }
  }
  EXPECT_EQ(sim.status(), SimulationStatus::ok);
  return e;
}

void expect_first_order(const char* what, double coarse, double fine) {
  std::printf("    %-34s dt 2e-4: %.3e   dt 1e-4: %.3e   ratio %.2f\n", what, coarse, fine, coarse / fine);
  EXPECT_GT(coarse / fine, 1.6) << what;
  EXPECT_LT(coarse / fine, 2.5) << what;
}

TEST(FreeFall, TheComAcceleratesWithGravityWithoutTorques) {
  const FlightErrors c = fly(2e-4, 0.0), f = fly(1e-4, 0.0);
  expect_first_order("CoM velocity - g t [m/s]", c.com_velocity, f.com_velocity);
  expect_first_order("CoM position - parabola [m]", c.com_position, f.com_position);
  // Against the 2 m/s the CoM gains in 0.2 s of fall, and the 0.2 m it falls.
  EXPECT_LT(f.com_velocity, 1e-3 * 9.81 * 0.2);
  EXPECT_LT(f.com_position, 1e-3 * 0.5 * 9.81 * 0.04);
}

TEST(FreeFall, MomentumIsConservedWithoutTorques) {
  const FlightErrors c = fly(2e-4, 0.0), f = fly(1e-4, 0.0);
  expect_first_order("linear momentum - m g t [kg m/s]", c.linear, f.linear);
  expect_first_order("angular momentum about CoM", c.angular, f.angular);
  EXPECT_LT(f.linear, 1e-3 * 58 * 9.81 * 0.2);
  EXPECT_LT(f.angular, 1e-3 * f.angular_scale) << "|L0| = " << f.angular_scale;
}

TEST(FreeFall, InternalTorquesChangeNeitherTheAngularMomentumNorTheComMotion) {
  // 50 rad/s^2 on every joint at 1.6 to 4.8 Hz (knee: 13 N m): the limbs flail, the
  // momentum does not care.
  const FlightErrors c = fly(2e-4, 50.0), f = fly(1e-4, 50.0);
  expect_first_order("CoM velocity - g t [m/s]", c.com_velocity, f.com_velocity);
  expect_first_order("linear momentum - m g t [kg m/s]", c.linear, f.linear);
  expect_first_order("angular momentum about CoM", c.angular, f.angular);
  std::printf("    top joint speed %.1f rad/s, limbs' gross angular momentum %.1f kg m^2/s, |L0| %.2f\n",
              f.top_speed, f.angular_gross, f.angular_scale);
  EXPECT_LT(f.com_velocity, 1e-3 * 9.81 * 0.2);
  // The limbs exchange far more angular momentum than the robot carries (|L0|): the
  // error is measured against what the dofs carry, as a first-order error must be.
  EXPECT_LT(f.angular, 1e-3 * f.angular_gross);
}

TEST(FreeFall, EnergyIsConservedToFirstOrderWithoutDampingOrContact) {
  const FlightErrors c = fly(2e-4, 0.0), f = fly(1e-4, 0.0);
  expect_first_order("total energy T + U [J]", c.energy, f.energy);
  // A first-order method's energy error scales as h times the fastest relative motion
  // (~30 rad/s here) times the energy: 1e-4 * 30 = 3e-3 of the initial kinetic energy.
  EXPECT_LT(f.energy, 3e-3 * f.kinetic) << "T0 = " << f.kinetic;
}

}  // namespace
}  // namespace sotvsa::simulation::test
