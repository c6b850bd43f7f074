// Stability of the joint stage at a steady operating point (paper §IV-D): the DDP's
// first feedback gain K0 is the LQR gain of the linearised problem; with the linearised
// plant (motors, spring, link) it gives a linear closed loop whose spectral radius must
// be below 1. The plant is linearised numerically, through the very simulator the
// scenarios use (so its sub-steps and the link feed-forward are included).
//
// State of the linear loop: y = (x1, x2, x1', x2', q'). The link position q is left out:
// the spring torque depends on theta1 - q only, so every q is an equilibrium of torque
// control (a neutral mode with eigenvalue exactly 1, not an instability).
// Operating point: tau* = 5 N m held against tau_ext = -5 N m, link at rest.
#include "scenarios.hpp"

#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <complex>
#include <cstdio>

using namespace sotvsa::vsa;
using namespace sotvsa::vsa::test;

namespace {

using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;
constexpr double kTau = 5.0;

struct OperatingPoint {
  double x1, x2;
};

OperatingPoint operating_point(const ActuatorModel& model) {
  const Scenario s = disturbance_scenario(model, nominal_x2(model));  // x1 with tau = 5
  return {s.initial_x1, nominal_x2(model)};
}

// One plant tick from y with motor accelerations given by `policy(x, q_accel)`.
template <class Policy>
Vec5 plant_step(const ActuatorModel& model, const Vec5& y, bool feedforward, Policy policy) {
  ActuatorPlant plant(model, 1e-4);
  PlantState st;
  st.q = 0.0;
  st.q_rate = y[4];
  st.theta1 = y[0];
  st.theta1_rate = y[2] + y[4];
  st.x2 = y[1];
  st.x2_rate = y[3];
  plant.set_state(st);
  const PlantOutput& before = plant.output();
  // The measured link acceleration includes the external torque holding the link.
  const double q_accel = (before.torque - plant.link().damping * y[4] - kTau) / plant.link().inertia;
  Eigen::Vector2d u = policy(before.spring_state, y[4]);
  if (feedforward) u[0] += q_accel;
  const PlantOutput& after = plant.step(u, -kTau);
  Vec5 next;
  next << after.spring_state, after.q_rate;
  return next;
}

template <class F>
Mat5 jacobian(F f, const Vec5& y0) {
  Mat5 J;
  const Vec5 scale(1e-6, 1e-6, 1e-4, 1e-5, 1e-4);
  for (int i = 0; i < 5; ++i) {
    Vec5 p = y0, m = y0;
    p[i] += scale[i];
    m[i] -= scale[i];
    J.col(i) = (f(p) - f(m)) / (2 * scale[i]);
  }
  return J;
}

double spectral_radius(const Mat5& A) {
  return Eigen::EigenSolver<Mat5>(A).eigenvalues().cwiseAbs().maxCoeff();
}

// Converged means converged here: the MPC's defaults stop where the applied control no
// longer changes, which is too coarse for finite differences of the policy.
VsaMpcSettings converged_settings(const ActuatorModel& model) { return test::converged_settings(model, 500, 1e-16); }

// Classical single-loop margins with the loop broken at motor 1's input (motor 2's loop
// closed): L(z) = -K1 (zI - A2)^-1 B1 on the unit circle, negative-feedback convention.
void margins(const Mat5& A_open, const Vec5& b1, const Eigen::Matrix<double, 1, 5>& k1, double dt,
             double& gain_margin_db, double& phase_margin_deg) {
  gain_margin_db = INFINITY;
  phase_margin_deg = INFINITY;
  std::complex<double> prev{};
  for (int i = 0; i <= 20000; ++i) {
    const double w = std::pow(10.0, -1.0 + 5.5 * i / 20000.0);  // 0.1 .. 3e4 rad/s
    if (w * dt >= M_PI) break;
    const std::complex<double> z = std::exp(std::complex<double>(0, w * dt));
    const Eigen::Matrix<std::complex<double>, 5, 5> M =
        z * Eigen::Matrix<std::complex<double>, 5, 5>::Identity() - A_open.cast<std::complex<double>>();
    const Eigen::Matrix<std::complex<double>, 5, 1> x = M.partialPivLu().solve(b1.cast<std::complex<double>>());
    const std::complex<double> L = -(k1.cast<std::complex<double>>() * x)(0, 0);
    if (i > 0) {
      if ((std::abs(prev) - 1.0) * (std::abs(L) - 1.0) <= 0) {  // gain crossover
        phase_margin_deg = std::min(phase_margin_deg, 180.0 + std::arg(L) * 180.0 / M_PI);
      }
      // Phase crossover (-180 deg) below unit gain: how much more gain the loop takes.
      // (At low frequency the double integrator also sits near -180 deg with a large
      // gain; those crossings bound a gain *reduction*, reported by the phase margin.)
      if (prev.imag() * L.imag() <= 0 && L.real() < 0 && std::abs(L) < 1.0) {
        gain_margin_db = std::min(gain_margin_db, -20.0 * std::log10(std::abs(L)));
      }
    }
    prev = L;
  }
}

void check_actuator(const ActuatorModel& model, bool feedforward) {
  const OperatingPoint op = operating_point(model);
  VsaMpc mpc(model, converged_settings(model));
  VsaMpcInput in;
  in.state << op.x1, op.x2, 0.0, 0.0;
  in.torque_ref = kTau;
  for (int i = 0; i < 5; ++i) mpc.step(in);  // warm start settles on the equilibrium
  const VsaMpcOutput& out = mpc.step(in);
  ASSERT_FALSE(out.fault);
  EXPECT_LT(out.control.norm(), 1e-3) << "the operating point is an equilibrium of the MPC";
  const Eigen::Matrix<double, 2, 4> K0 = mpc.solver().feedback_gain(0);
  const Eigen::Vector4d x_star = in.state;
  const Eigen::Vector2d u_star = out.control;

  Vec5 y0;
  y0 << op.x1, op.x2, 0.0, 0.0, 0.0;
  // 1. DDP gains (the paper's argument): u = u* + K0 (x - x*).
  const auto lqr_policy = [&](const Eigen::Vector4d& x, double) -> Eigen::Vector2d {
    return u_star + K0 * (x - x_star);
  };
  const Mat5 A_lqr = jacobian([&](const Vec5& y) { return plant_step(model, y, feedforward, lqr_policy); }, y0);
  // 2. The nonlinear MPC itself, re-solved to convergence from each perturbed state.
  const auto mpc_policy = [&](const Eigen::Vector4d& x, double q_rate) -> Eigen::Vector2d {
    VsaMpc fresh(model, converged_settings(model));
    VsaMpcInput pin = in;
    pin.state = x;
    pin.link_rate = q_rate;
    return fresh.step(pin).control;
  };
  const Mat5 A_mpc = jacobian([&](const Vec5& y) { return plant_step(model, y, feedforward, mpc_policy); }, y0);
  const double rho_lqr = spectral_radius(A_lqr);
  const double rho_mpc = spectral_radius(A_mpc);

  // Margins: open loop with motor 1's loop broken.
  const auto zero_u1 = [&](const Eigen::Vector4d& x, double) -> Eigen::Vector2d {
    Eigen::Vector2d u = u_star + K0 * (x - x_star);
    u[0] = u_star[0];
    return u;
  };
  const Mat5 A_open = jacobian([&](const Vec5& y) { return plant_step(model, y, feedforward, zero_u1); }, y0);
  Vec5 b1;
  {
    const double h = 1e-3;
    const auto bump = [&](double d) {
      return plant_step(model, y0, feedforward, [&](const Eigen::Vector4d& x, double) -> Eigen::Vector2d {
        Eigen::Vector2d u = u_star + K0 * (x - x_star);
        u[0] = u_star[0] + d;
        return u;
      });
    };
    b1 = (bump(h) - bump(-h)) / (2 * h);
  }
  Eigen::Matrix<double, 1, 5> k1 = Eigen::Matrix<double, 1, 5>::Zero();
  k1.head<4>() = K0.row(0);
  double gm = 0, pm = 0;
  margins(A_open, b1, k1, 1e-4, gm, pm);

  const Eigen::VectorXcd eig = Eigen::EigenSolver<Mat5>(A_lqr).eigenvalues();
  std::printf("STABILITY | %-7s | feed-forward %-3s | rho(DDP gains) %.6f | rho(nonlinear MPC) %.6f | "
              "gain margin %.1f dB | phase margin %.1f deg\n",
              std::string(model.name()).c_str(), feedforward ? "on" : "off", rho_lqr, rho_mpc, gm, pm);
  std::printf("          eigenvalues:");
  for (int i = 0; i < 5; ++i) std::printf(" (%.5f%+.5fi)", eig[i].real(), eig[i].imag());
  std::printf("\n");
  EXPECT_LT(rho_lqr, 1.0);
  EXPECT_LT(rho_mpc, 1.0);
  // The DDP's gains are the local MPC law: the two loops agree.
  EXPECT_NEAR(rho_lqr, rho_mpc, 1e-3);
}

}  // namespace

TEST(Stability, AwasClosedLoopWithDdpGainsHasSpectralRadiusBelowOne) { check_actuator(AwasModel(), true); }
TEST(Stability, MaccepaClosedLoopWithDdpGainsHasSpectralRadiusBelowOne) { check_actuator(MaccepaModel(), true); }
TEST(Stability, AwasIsStableWithoutLinkFeedForward) { check_actuator(AwasModel(), false); }
TEST(Stability, MaccepaIsStableWithoutLinkFeedForward) { check_actuator(MaccepaModel(), false); }
