// Actuator models: analytic derivatives against central finite differences, the
// published closed forms, and parameters by name.
#include "vsa/math/awas_model.hpp"
#include "vsa/math/barrier.hpp"
#include "vsa/math/fast_trig.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/sea_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

using namespace sotvsa::vsa;

namespace {

// Relative check |a - b| <= tol * (|b| + scale), scale the magnitude of the quantity.
void expect_close(double analytic, double numeric, double scale, const char* what, double x1, double x2) {
  EXPECT_NEAR(analytic, numeric, 1e-6 * (std::abs(numeric) + scale))
      << what << " at x1=" << x1 << " x2=" << x2;
}

void check_derivatives(const ActuatorModel& model, double x1, double x2) {
  SpringMaps m;
  model.evaluate(x1, x2, m, MapOrder::kHessian);
  // Steps ~ 1e-5 of each coordinate's range: central differences err O(h^2).
  const double h[2] = {1e-6, 1e-7};
  SpringMaps p, n;
  for (int i = 0; i < 2; ++i) {
    const double dx1 = i == 0 ? h[0] : 0.0;
    const double dx2 = i == 1 ? h[1] : 0.0;
    model.evaluate(x1 + dx1, x2 + dx2, p, MapOrder::kGradient);
    model.evaluate(x1 - dx1, x2 - dx2, n, MapOrder::kGradient);
    const double scale_tau = std::abs(m.torque_gradient[i]) + std::abs(m.stiffness) * (i == 0 ? 1 : 10);
    expect_close(m.torque_gradient[i], (p.torque - n.torque) / (2 * h[i]), scale_tau, "dtau", x1, x2);
    expect_close(m.stiffness_gradient[i], (p.stiffness - n.stiffness) / (2 * h[i]), scale_tau, "dK", x1, x2);
    for (int j = 0; j < 2; ++j) {
      const double scale = std::abs(m.stiffness_gradient[j]) + scale_tau * 10;
      expect_close(m.torque_hessian(j, i), (p.torque_gradient[j] - n.torque_gradient[j]) / (2 * h[i]), scale,
                   "d2tau", x1, x2);
      expect_close(m.stiffness_hessian(j, i),
                   (p.stiffness_gradient[j] - n.stiffness_gradient[j]) / (2 * h[i]), scale * 10, "d2K", x1, x2);
    }
  }
  EXPECT_DOUBLE_EQ(m.torque_hessian(0, 1), m.torque_hessian(1, 0));
  EXPECT_DOUBLE_EQ(m.stiffness_hessian(0, 1), m.stiffness_hessian(1, 0));
}

std::vector<std::pair<double, double>> grid(const ActuatorModel& model) {
  const ActuatorLimits& l = model.limits();
  std::vector<std::pair<double, double>> points;
  for (double f1 : {-0.9, -0.4, 0.0, 0.3, 0.95}) {
    for (double f2 : {0.05, 0.5, 0.97}) {
      points.emplace_back(f1 * l.x1_max, l.x2_min + f2 * (l.x2_max - l.x2_min));
    }
  }
  return points;
}

}  // namespace

TEST(AwasModel, DerivativesMatchFiniteDifferences) {
  AwasModel model;
  for (auto [x1, x2] : grid(model)) check_derivatives(model, x1, x2);
}

TEST(MaccepaModel, DerivativesMatchFiniteDifferences) {
  MaccepaModel model;
  for (auto [x1, x2] : grid(model)) check_derivatives(model, x1, x2);
}

TEST(AwasModel, StiffnessRangeAtRestMatchesTheSizingTable) {
  // docs/actuators.md: 80-2000 N m/rad at phi = 0 over r in [0.02, 0.10].
  AwasModel model;
  EXPECT_NEAR(model.stiffness(0.0, 0.02), 80.0, 1e-9);
  EXPECT_NEAR(model.stiffness(0.0, 0.10), 2000.0, 1e-9);
  EXPECT_NEAR(model.torque(0.1, 0.10), 1e5 * 0.01 * std::sin(0.2), 1e-9);
}

TEST(MaccepaModel, StiffnessAtRestIsLinearInPretension) {
  // K(0) = k B C P / (C - B) [derived in docs/actuators.md]: 470 N m/rad at P = 0.2.
  MaccepaModel model;
  for (double p : {0.0, 0.05, 0.2}) {
    EXPECT_NEAR(model.stiffness(0.0, p), 2e4 * 0.08 * 0.25 * p / 0.17, 1e-9);
  }
  EXPECT_NEAR(model.torque(0.0, 0.1), 0.0, 1e-12);
}

TEST(ActuatorModel, ParametersAreSettableByName) {
  AwasModel model;
  model.set_parameter("k", 2e5);
  EXPECT_DOUBLE_EQ(model.parameter("k"), 2e5);
  EXPECT_NEAR(model.stiffness(0.0, 0.1), 4000.0, 1e-9);
  model.set_parameter("x1_max", 0.2);
  EXPECT_DOUBLE_EQ(model.limits().x1_max, 0.2);
}

TEST(ActuatorModel, UnknownParameterNameIsAnErrorListingValidNames) {
  MaccepaModel model;
  try {
    model.set_parameter("stiffnes", 1.0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("MACCEPA"), std::string::npos) << msg;
    EXPECT_NE(msg.find("stiffnes"), std::string::npos) << msg;
    EXPECT_NE(msg.find("x1_rate_max"), std::string::npos) << msg;
  }
}

TEST(ActuatorModel, InconsistentParameterIsRejectedAndLeavesTheModelUnchanged) {
  MaccepaModel model;
  EXPECT_THROW(model.set_parameter("B", 0.3), std::invalid_argument);  // B > C
  EXPECT_DOUBLE_EQ(model.parameter("B"), 0.08);
  EXPECT_THROW(model.set_parameter("x1_min", 1.0), std::invalid_argument);  // min > max
  EXPECT_DOUBLE_EQ(model.limits().x1_min, -0.6);
}

TEST(ActuatorModel, ItsRevisionChangesWithEveryParameterChangeOnly) {
  AwasModel a;
  const AwasModel copy = a;
  EXPECT_EQ(copy.revision(), a.revision());  // equal parameters
  EXPECT_NE(AwasModel().revision(), a.revision());
  const auto before = a.revision();
  EXPECT_THROW(a.set_parameter("x1_min", 1.0), std::invalid_argument);  // min > max: refused
  EXPECT_EQ(a.revision(), before);
  a.set_parameter("x1_accel_max", 1000.0);
  EXPECT_NE(a.revision(), before);
  EXPECT_NE(a.revision(), copy.revision());
}

TEST(SeaModel, IsALinearSpringThroughTheSameInterface) {
  SeaModel model;
  model.set_parameter("k", 500.0);
  std::unique_ptr<ActuatorModel> base = std::make_unique<SeaModel>(model);
  SpringMaps m;
  base->evaluate(0.02, 123.0, m, MapOrder::kHessian);
  EXPECT_DOUBLE_EQ(m.torque, 10.0);
  EXPECT_DOUBLE_EQ(m.stiffness, 500.0);
  EXPECT_EQ(base->name(), "SEA");
}

TEST(Barrier, IsZeroBeyondMarginInfiniteAtLimitAndTwiceDifferentiable) {
  const double eps = 0.02;
  EXPECT_EQ(barrier_of_distance(eps, eps).value, 0.0);
  EXPECT_EQ(barrier_of_distance(2 * eps, eps).value, 0.0);
  EXPECT_TRUE(std::isinf(barrier_of_distance(0.0, eps).value));
  EXPECT_TRUE(std::isinf(barrier_of_distance(-1e-3, eps).value));
  // C^2 at d = eps: at d = eps (1 - delta) value, slope and curvature vanish like
  // delta^3, delta^2 / eps and 6 delta / eps^2 (Taylor expansion of the closed form).
  for (double delta : {1e-3, 1e-4, 1e-5}) {
    const BarrierValue near = barrier_of_distance(eps * (1 - delta), eps);
    EXPECT_LT(near.value, 1.1 * delta * delta * delta);
    EXPECT_LT(std::abs(near.first) * eps, 3.1 * delta * delta);
    EXPECT_LT(std::abs(near.second) * eps * eps, 6.1 * delta);
  }
  // Derivatives against finite differences inside.
  for (double d : {0.1 * eps, 0.5 * eps, 0.9 * eps}) {
    const double h = 1e-7 * eps;
    const BarrierValue b = barrier_of_distance(d, eps);
    const double fd1 = (barrier_of_distance(d + h, eps).value - barrier_of_distance(d - h, eps).value) / (2 * h);
    const double fd2 = (barrier_of_distance(d + h, eps).first - barrier_of_distance(d - h, eps).first) / (2 * h);
    EXPECT_NEAR(b.first, fd1, 1e-5 * (std::abs(fd1) + 1));
    EXPECT_NEAR(b.second, fd2, 1e-5 * (std::abs(fd2) + 1));
    EXPECT_GE(b.second, 0.0);  // convex
  }
}

// The acceleration barrier's smooth part: c (x^2 + x^4 + x^6 + x^8) of x = (u - mid) / half.
// Derivatives against finite differences, convex, and never flat away from the middle:
// its curvature at x is at least 2 c / half^2 (the point of it, barrier.hpp).
TEST(Barrier, TheSmoothPartIsConvexWithItsCurvatureNeverBelowItsMiddleValue) {
  const double mid = 1.0, half = 20.0, c = 0.003;
  const auto at = [&](double u) { return smooth_barrier_part(u, mid, 1.0 / half, c); };
  EXPECT_EQ(at(mid).value, 0.0);
  EXPECT_DOUBLE_EQ(at(mid + half).value, 4.0 * c);  // x = 1: four terms of 1
  for (double x : {-0.95, -0.6, -0.3, 0.0, 0.2, 0.6, 0.9}) {
    const double u = mid + x * half, h = 1e-6 * half;
    const BarrierValue b = at(u);
    EXPECT_NEAR(b.value, c * (x * x + std::pow(x, 4) + std::pow(x, 6) + std::pow(x, 8)), 1e-15);
    const double fd1 = (at(u + h).value - at(u - h).value) / (2 * h);
    const double fd2 = (at(u + h).first - at(u - h).first) / (2 * h);
    EXPECT_NEAR(b.first, fd1, 1e-6 * (std::abs(fd1) + 1e-6)) << x;
    EXPECT_NEAR(b.second, fd2, 1e-6 * (std::abs(fd2) + 1e-6)) << x;
    EXPECT_GE(b.second, 2.0 * c / (half * half) * (1 - 1e-12)) << x;
  }
}

// The models' polynomial sin/cos against libm over the whole range it claims (|x| <=
// pi/4), and the libm fallback beyond it. The Taylor remainder there is below 5e-17,
// so what is left is rounding: a few ulp of 1.
TEST(SmallAngleSincos, MatchesLibmToAFewUlpAndFallsBackOutsideItsRange) {
  double worst = 0.0;
  for (int i = -100000; i <= 100000; ++i) {
    const double x = 0.78539816339744831 * i / 100000.0;
    double s, c;
    sotvsa::vsa::small_angle_sincos(x, s, c);
    worst = std::max({worst, std::abs(s - std::sin(x)), std::abs(c - std::cos(x))});
  }
  EXPECT_LT(worst, 4.0 * std::numeric_limits<double>::epsilon()) << worst;
  double s, c;
  sotvsa::vsa::small_angle_sincos(2.5, s, c);
  EXPECT_EQ(s, std::sin(2.5));
  EXPECT_EQ(c, std::cos(2.5));
  sotvsa::vsa::small_angle_sincos(std::nan(""), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}
