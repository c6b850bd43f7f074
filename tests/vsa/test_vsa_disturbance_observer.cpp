// The MPC's torque-offset observer (VsaMpcSettings::disturbance_observer_rate) against its
// closed forms, in the closed loop of a JointLoop whose plant puts a torque at the
// actuator's output (in the measured torque, not in the spring law):
// * its estimate after n ticks of a constant offset d is d (1 - (1 - a)^n), a = 1 - e^(-L dt);
// * the torque error then decays at the observer's rate L (the MPC, at ~1000 rad/s, is
//   faster), to nothing, where without the observer the offset d stays;
// * a ramp of slope r leaves the estimate (1 - a) r dt / a behind, and the torque the
//   offset r dt / a plus the MPC's own lag on a ramp reference (measured without
//   disturbance, superposition);
// * a missing measurement (NaN) holds the estimate; 0 (the default) changes nothing.
#include "vsa/math/awas_model.hpp"
#include "vsa/math/joint_loop.hpp"
#include "vsa/math/maccepa_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <cstdio>
#include <stdexcept>
#include <string>

using namespace sotvsa::vsa;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDt = 1e-4;

VsaMpcSettings settings_with(const ActuatorModel& model, double rate) {
  VsaMpcSettings s;
  s.weights = default_weights(model);
  s.disturbance_observer_rate = rate;
  return s;
}

// A loop holding `torque` from rest for 30 ms (converged), mid-range stiffness.
void settle(JointLoop& loop, const ActuatorModel& model, double torque) {
  const ActuatorLimits& l = model.limits();
  loop.reset(0.0, 0.5 * (l.x2_min + l.x2_max));
  for (int i = 0; i < 300; ++i) loop.step(torque);
}

}  // namespace

TEST(DisturbanceObserver, AConstantOffsetIsEstimatedAsItsClosedFormAndItsErrorDecaysAtTheObserversRate) {
  AwasModel awas;
  MaccepaModel maccepa;
  for (const ActuatorModel* model : {static_cast<const ActuatorModel*>(&awas), static_cast<const ActuatorModel*>(&maccepa)}) {
    SCOPED_TRACE(model->name());
    const double rate = 200.0;  // 5 ms: slower than the MPC, so it sets the late decay
    const double a = -std::expm1(-rate * kDt);
    const double tau_ref = 5.0, d = 5.0;
    JointLoop loop(*model, settings_with(*model, rate));
    settle(loop, *model, tau_ref);
    EXPECT_NEAR(loop.mpc().output().disturbance_estimate, 0.0, 1e-12);
    // Tick 0 applies d in the plant; the MPC sees it from tick 1 on.
    loop.step(tau_ref, kNaN, 0.0, 0.0, d);
    double worst_estimate_error = 0.0, error_10ms = 0.0, error_20ms = 0.0;
    for (int n = 1; n <= 600; ++n) {
      const JointSample& y = loop.step(tau_ref, kNaN, 0.0, 0.0, d);
      const double closed_form = d * (1.0 - std::pow(1.0 - a, n));
      worst_estimate_error = std::max(worst_estimate_error, std::abs(loop.mpc().output().disturbance_estimate - closed_form));
      if (n == 100) error_10ms = y.torque - tau_ref;
      if (n == 200) error_20ms = y.torque - tau_ref;
    }
    // The innovation is d to rounding: the estimate is the filter's closed form.
    EXPECT_LT(worst_estimate_error, 1e-12 * d);
    // Late on the error is G(-L) d e^(-L t): its ratio over 10 ms is e^(-L 10 ms).
    ASSERT_GT(error_10ms, 0.0);
    EXPECT_NEAR(error_20ms / error_10ms, std::exp(-rate * 0.01), 0.02 * std::exp(-rate * 0.01));
    // And it goes to nothing (e^(-12) d after 60 ms would be 3e-5 N m).
    EXPECT_LT(std::abs(loop.sample().torque - tau_ref), 1e-4);
    std::printf("    %s: error 10 ms after %.4f N m, 20 ms %.5f (ratio %.4f, closed form %.4f), 60 ms %.1e\n",
                std::string(model->name()).c_str(), error_10ms, error_20ms, error_20ms / error_10ms, std::exp(-rate * 0.01),
                loop.sample().torque - tau_ref);

    // Without the observer (the default) the offset stays: the cost has no integral action.
    JointLoop plain(*model, settings_with(*model, 0.0));
    settle(plain, *model, tau_ref);
    for (int n = 0; n <= 600; ++n) plain.step(tau_ref, kNaN, 0.0, 0.0, d);
    EXPECT_NEAR(plain.sample().torque - tau_ref, d, 1e-3);
    EXPECT_EQ(plain.mpc().output().disturbance_estimate, 0.0);
  }
}

TEST(DisturbanceObserver, ARampLeavesTheOffsetsOfItsClosedForm) {
  AwasModel model;
  const double rate = 1000.0, slope = 100.0;  // [1/s], [N m/s]: 5 N m in 50 ms
  const double a = -std::expm1(-rate * kDt);
  const double tau_ref = 5.0;
  const int ticks = 500;
  JointLoop loop(model, settings_with(model, rate));
  settle(loop, model, tau_ref);
  for (int k = 0; k < ticks; ++k) loop.step(tau_ref, kNaN, 0.0, 0.0, slope * kDt * (k + 1));
  // The estimate trails the innovation: the offset of the plant's last tick before the
  // MPC's, r dt (ticks - 1).
  const double innovation = slope * kDt * (ticks - 1);
  EXPECT_NEAR(innovation - loop.mpc().output().disturbance_estimate, (1.0 - a) * slope * kDt / a, 1e-9);
  const double torque_offset = loop.sample().torque - tau_ref;

  // The MPC's own lag on the spring's reference tau* - d_hat, a ramp of slope -r (not
  // previewed), without any disturbance.
  JointLoop lag_loop(model, settings_with(model, 0.0));
  settle(lag_loop, model, tau_ref);
  double ref = tau_ref;
  for (int k = 0; k < ticks; ++k) {
    ref = tau_ref - slope * kDt * k;
    lag_loop.step(ref);
  }
  const double lag = lag_loop.sample().torque - ref;
  const double predicted = slope * kDt / a + lag;
  std::printf("    ramp %.0f N m/s, L = %.0f /s: torque offset %.5f N m, closed form r dt / a %.5f + MPC lag %.5f = %.5f\n",
              slope, rate, torque_offset, slope * kDt / a, lag, predicted);
  EXPECT_NEAR(torque_offset, predicted, 1e-3 * std::abs(predicted));
}

TEST(DisturbanceObserver, AMissingMeasurementHoldsTheEstimateAndResetForgetsIt) {
  AwasModel model;
  VsaMpc mpc(model, settings_with(model, 1000.0));
  const double a = -std::expm1(-1000.0 * kDt);
  VsaMpcInput in;
  in.state << 0.005, 0.06, 0.0, 0.0;
  in.torque_ref = 3.0;
  in.measured_torque = model.torque(0.005, 0.06) + 2.0;
  mpc.step(in);
  EXPECT_NEAR(mpc.output().disturbance_estimate, 2.0 * a, 1e-12);
  in.measured_torque = kNaN;
  mpc.step(in);
  EXPECT_NEAR(mpc.output().disturbance_estimate, 2.0 * a, 1e-12);
  EXPECT_FALSE(mpc.output().fault);  // no measurement is no fault
  // The spring is asked for tau* - d_hat.
  EXPECT_DOUBLE_EQ(mpc.problem().torque_ref(0), 3.0 - 2.0 * a);
  mpc.reset();
  EXPECT_EQ(mpc.output().disturbance_estimate, 0.0);
}

TEST(DisturbanceObserver, ABadRateIsRefusedWithAClearMessage) {
  AwasModel model;
  for (double bad : {-1.0, std::numeric_limits<double>::infinity(), kNaN}) {
    try {
      VsaMpc mpc(model, settings_with(model, bad));
      ADD_FAILURE() << "rate " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("disturbance_observer_rate"), std::string::npos) << e.what();
    }
  }
}
