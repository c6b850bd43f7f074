// Conservation laws: energy in free unactuated motion without gravity, and the momentum of
// a free-floating robot in flight; the centroidal momentum matrix against the momentum
// summed over bodies.
//
// Integrator: classical RK4 on (q, v) with q advanced by the exponential map of the model
// (configuration.hpp). On a fixed-base robot q is a vector space and RK4 is fourth order,
// so the energy drift over a run scales like dt^4. With a free flyer the stages are
// combined in one chart, which RK4 does not make exactly fourth order on SE(3); the
// momentum test checks the drift shrinks with dt rather than a fixed order.
#include <gtest/gtest.h>

#include "dynamics/math/aba.hpp"
#include "dynamics/math/center_of_mass.hpp"
#include "dynamics/math/centroidal.hpp"
#include "dynamics/math/configuration.hpp"
#include "dynamics/math/energy.hpp"
#include "robots.hpp"

namespace sotvsa::dynamics::test {
namespace {

// One RK4 step of qdd = aba(q, v, 0).
void rk4_step(const Model& m, Data& d, Eigen::VectorXd& q, Eigen::VectorXd& v, double dt) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.nv);
  Eigen::VectorXd qs(m.nq);
  const Eigen::VectorXd k1v = v, k1a = aba(m, d, q, v, zero);
  integrate(m, q, 0.5 * dt * k1v, qs);
  const Eigen::VectorXd k2v = v + 0.5 * dt * k1a, k2a = aba(m, d, qs, k2v, zero);
  integrate(m, q, 0.5 * dt * k2v, qs);
  const Eigen::VectorXd k3v = v + 0.5 * dt * k2a, k3a = aba(m, d, qs, k3v, zero);
  integrate(m, q, dt * k3v, qs);
  const Eigen::VectorXd k4v = v + dt * k3a, k4a = aba(m, d, qs, k4v, zero);
  Eigen::VectorXd qn(m.nq);
  integrate(m, q, dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v), qn);
  q = qn;
  v += dt / 6.0 * (k1a + 2 * k2a + 2 * k3a + k4a);
}

class FixedBaseOn : public RobotTest {
protected:
  RootJoint root_joint() const override { return RootJoint::fixed; }
};
SOTVSA_ON_ROBOTS(FixedBaseOn);

using FreeFloatingOn = RobotTest;
SOTVSA_ON_ROBOTS(FreeFloatingOn);

// Relative energy drift over `steps` RK4 steps from the fixture's state.
double energy_drift(const Model& m, Data& d, Eigen::VectorXd q, Eigen::VectorXd v, double dt,
                    int steps) {
  const double E0 = kinetic_energy(m, d, q, v);
  double worst = 0.0;
  for (int s = 0; s < steps; ++s) {
    rk4_step(m, d, q, v, dt);
    worst = std::max(worst, std::abs(kinetic_energy(m, d, q, v) - E0) / E0);
  }
  return worst;
}

TEST_P(FixedBaseOn, EnergyIsConservedInFreeMotionWithoutGravityToRk4Accuracy) {
  model->gravity.setZero();
  randomize(1.0);
  // 0.2 s of motion from joint speeds up to 1 rad/s. RK4's error per unit time is
  // ~ dt^4 times the fifth derivative; at dt = 1 ms the drift must stay below 1e-8 of the
  // energy, and halving dt must divide it by about 16 (we require at least 8).
  const double coarse = energy_drift(*model, *data, q, v, 2e-3, 100);
  const double fine = energy_drift(*model, *data, q, v, 1e-3, 200);
  RecordProperty("energy_drift_dt2ms", std::to_string(coarse));
  RecordProperty("energy_drift_dt1ms", std::to_string(fine));
  std::printf("    relative energy drift: dt 2 ms %.2e, dt 1 ms %.2e\n", coarse, fine);
  EXPECT_LT(fine, 1e-8);
  EXPECT_GT(coarse / fine, 8.0) << "coarse " << coarse << " fine " << fine;
}

TEST_P(FreeFloatingOn, EnergyIsConservedInFlightWithoutGravity) {
  model->gravity.setZero();
  randomize(1.0);
  const double drift = energy_drift(*model, *data, q, v, 1e-3, 200);
  std::printf("    relative energy drift (free flyer, dt 1 ms): %.2e\n", drift);
  EXPECT_LT(drift, 1e-6);
}

TEST_P(FreeFloatingOn, MomentumRateIsZeroInFlightWithoutGravity) {
  model->gravity.setZero();
  randomize(2.0);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(model->nv);
  const Eigen::VectorXd ddq = aba(*model, *data, q, v, tau);
  const Force dh = centroidal_momentum_rate(*model, *data, q, v, ddq);
  const Force h = data->hg;
  EXPECT_GT(h.lin.norm() + h.ang.norm(), 0.1);
  EXPECT_LT(dh.lin.norm(), 1e-9);
  EXPECT_LT(dh.ang.norm(), 1e-9);
}

TEST_P(FreeFloatingOn, MomentumRateWithGravityIsWeightInFlight) {
  randomize(2.0);
  // Joints actuated with arbitrary torques: internal forces never change the momentum.
  const Eigen::VectorXd tau = [&] {
    Eigen::VectorXd t = Eigen::VectorXd::Random(model->nv) * 5.0;
    t.head<6>().setZero();  // no force on the free flyer: the robot is in flight
    return t;
  }();
  const Eigen::VectorXd ddq = aba(*model, *data, q, v, tau);
  const Force dh = centroidal_momentum_rate(*model, *data, q, v, ddq);
  EXPECT_LT((dh.lin - model->total_mass * model->gravity).norm(), 1e-9);
  EXPECT_LT(dh.ang.norm(), 1e-9);
}

TEST_P(FreeFloatingOn, MomentumIsConservedAlongAFlightWithoutGravity) {
  model->gravity.setZero();
  randomize(1.0);
  auto drift = [&](double dt, int steps) {
    Eigen::VectorXd qq = q, vv = v;
    centroidal_momentum_rate(*model, *data, qq, vv, Eigen::VectorXd::Zero(model->nv));
    // The linear momentum and the angular momentum about the (moving) CoM are both
    // constant when no external force acts.
    const Vector6 h0 = data->hg.vector();
    double worst = 0.0;
    for (int s = 0; s < steps; ++s) {
      rk4_step(*model, *data, qq, vv, dt);
      centroidal_momentum_rate(*model, *data, qq, vv, Eigen::VectorXd::Zero(model->nv));
      worst = std::max(worst, (data->hg.vector() - h0).norm() / h0.norm());
    }
    return worst;
  };
  const double coarse = drift(2e-3, 100), fine = drift(1e-3, 200);
  std::printf("    relative momentum drift: dt 2 ms %.2e, dt 1 ms %.2e\n", coarse, fine);
  EXPECT_LT(fine, 1e-6);
  EXPECT_LT(fine, coarse) << "coarse " << coarse << " fine " << fine;
}

TEST_P(FreeFloatingOn, CentroidalMomentumMatrixTimesVelocityIsTheMomentumSummedOverBodies) {
  randomize(2.0);
  const Matrix6x Ag = centroidal_momentum_matrix(*model, *data, q, v);
  const Vector6 Agv = Ag * v;
  // Independent: sum over bodies of oXi* (I_i v_i), moved to the CoM.
  centroidal_momentum_rate(*model, *data, q, v, a);
  EXPECT_LT((Agv - data->hg.vector()).norm(), 1e-12 * Agv.norm());
  // Linear part: m times the CoM velocity.
  center_of_mass(*model, *data, q, v, a);
  EXPECT_LT((Agv.head<3>() - model->total_mass * data->vcom).norm(), 1e-12 * Agv.norm());
}

TEST_P(FreeFloatingOn, CentroidalMomentumDriftMatchesFiniteDifferencesOfAgTimesVelocity) {
  randomize(2.0);
  const Vector6 drift = centroidal_momentum_drift(*model, *data, q, v).vector();
  const double h = 1e-6;
  Eigen::VectorXd qp(model->nq), qm(model->nq);
  integrate(*model, q, h * v, qp);
  integrate(*model, q, -h * v, qm);
  const Matrix6x Agp = centroidal_momentum_matrix(*model, *data, qp, v);
  const Matrix6x Agm = centroidal_momentum_matrix(*model, *data, qm, v);
  const Vector6 fd = (Agp - Agm) * v / (2 * h);
  EXPECT_GT(drift.norm(), 0.1);
  EXPECT_LT((fd - drift).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, drift.norm()));
}

TEST_P(FreeFloatingOn, CentroidalMomentumMatrixRateIsAgTimesAccelerationPlusDrift) {
  randomize(2.0, 3.0);
  const Matrix6x Ag = centroidal_momentum_matrix(*model, *data, q, v);
  const Vector6 drift = centroidal_momentum_drift(*model, *data, q, v).vector();
  const Vector6 rate = centroidal_momentum_rate(*model, *data, q, v, a).vector();
  EXPECT_LT((rate - (Ag * a + drift)).norm(), 1e-11 * rate.norm());
}

}  // namespace
}  // namespace sotvsa::dynamics::test
