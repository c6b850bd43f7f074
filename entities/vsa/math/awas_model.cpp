#include "vsa/math/awas_model.hpp"

#include "vsa/math/fast_trig.hpp"
#include "vsa/math/spring_laws.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

namespace sotvsa::vsa {

namespace {
constexpr std::array<ParameterInfo, 1> kInfo{{
    {"k", "stiffness of each of the two springs [N/m]"},
}};
}  // namespace

AwasModel::AwasModel() {
  limits_.x1_min = -0.25;
  limits_.x1_max = 0.25;
  limits_.x2_min = 0.02;
  limits_.x2_max = 0.10;
  // [proposal] rates (docs/actuators.md, "The limits in the model"): the lever 0.4 m/s both
  // ways, min -> max stiffness in 0.08 / 0.4 + 0.4 / 40 = 0.21 s (MOD-AwAS: < 0.2 s [pub]).
  // Motor 1 at 6 rad/s for the paper's single-actuator experiments; the HRP-2 joints take
  // the proposed 13 (hrp2.actuator_sizes, docs/actuators.md), where the MPC holds the
  // deflection limit too (test_vsa_mpc AggressiveReferences runs both).
  limits_.x1_rate_max = 6.0;
  limits_.x2_rate_max = 0.4;
  limits_.x2_rate_down_max = 0.4;
  // [proposal] acceleration loop bandwidth of the motors (not in the publications).
  limits_.x1_accel_max = 2000.0;
  limits_.x2_accel_max = 40.0;
}

std::span<const ParameterInfo> AwasModel::model_parameter_info() const { return kInfo; }

double* AwasModel::model_parameter(int index) { return index == 0 ? &k_ : nullptr; }

void AwasModel::check_parameters() const {
  if (!(k_ > 0)) throw std::invalid_argument("AwAS.k must be > 0");
  if (!(limits_.x2_min > 0)) throw std::invalid_argument("AwAS.x2_min (lever r) must be > 0");
}

void AwasModel::evaluate(double x1, double x2, SpringMaps& m, MapOrder order) const {
  double s, c;
  small_angle_sincos(2.0 * x1, s, c);
  SpringTerms<double> t;
  awas_torque_terms(k_, x2, s, c, t);
  m.torque = t.torque;
  m.stiffness = t.stiffness;
  if (order == MapOrder::kValue) return;
  awas_stiffness_gradient(k_, x2, s, c, t);
  // d/d phi and d/d r of tau and K.
  m.torque_gradient << t.torque_dx1, t.torque_dx2;
  m.stiffness_gradient << t.stiffness_dx1, t.stiffness_dx2;
  if (order == MapOrder::kGradient) return;
  const double r = x2, kr2 = k_ * r * r;
  m.torque_hessian << -4.0 * kr2 * s, 4.0 * k_ * r * c,
                      4.0 * k_ * r * c, 2.0 * k_ * s;
  m.stiffness_hessian << -8.0 * kr2 * c, -8.0 * k_ * r * s,
                         -8.0 * k_ * r * s, 4.0 * k_ * c;
}

}  // namespace sotvsa::vsa
