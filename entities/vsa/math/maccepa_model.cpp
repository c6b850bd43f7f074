#include "vsa/math/maccepa_model.hpp"

#include "vsa/math/fast_trig.hpp"
#include "vsa/math/spring_laws.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

namespace sotvsa::vsa {

namespace {
constexpr std::array<ParameterInfo, 3> kInfo{{
    {"k", "spring constant [N/m]"},
    {"B", "lever length on the equilibrium motor [m]"},
    {"C", "distance of the link pin from the axis, C > B [m]"},
}};
}  // namespace

MaccepaModel::MaccepaModel() {
  limits_.x1_min = -0.6;
  limits_.x1_max = 0.6;
  limits_.x2_min = 0.0;
  limits_.x2_max = 0.20;
  // [proposal] rates (docs/actuators.md, "The limits in the model"): the pretension
  // asymmetric, 0.1 m/s raising K (against the spring, 400 W at full pretension), 0.7 m/s
  // lowering it (the spring drives, the motor brakes): min -> max 0.2 / 0.1 + 0.1 / 20 =
  // 2.0 s, max -> min 0.2 / 0.7 + 0.7 / 20 = 0.32 s. Motor 1 at 6 rad/s, as AwAS's (13 on
  // HRP-2: at 13 its free stiffness drifts to the soft end on the pulses of test_vsa_mpc
  // FreeStiffness, docs/actuators.md).
  limits_.x1_rate_max = 6.0;
  limits_.x2_rate_max = 0.1;
  limits_.x2_rate_down_max = 0.7;
  // [proposal] acceleration loop bandwidth of the motors (not in the publications).
  limits_.x1_accel_max = 2000.0;
  limits_.x2_accel_max = 20.0;
}

std::span<const ParameterInfo> MaccepaModel::model_parameter_info() const { return kInfo; }

double* MaccepaModel::model_parameter(int index) {
  switch (index) {
    case 0: return &k_;
    case 1: return &b_;
    case 2: return &c_;
    default: return nullptr;
  }
}

void MaccepaModel::check_parameters() const {
  if (!(k_ > 0)) throw std::invalid_argument("MACCEPA.k must be > 0");
  if (!(b_ > 0) || !(c_ > b_)) throw std::invalid_argument("MACCEPA needs 0 < B < C");
}

void MaccepaModel::evaluate(double x1, double x2, SpringMaps& m, MapOrder order) const {
  double s, c;
  small_angle_sincos(x1, s, c);
  const double inv_l = 1.0 / std::sqrt(maccepa_length_squared(b_, c_, c));
  MaccepaTerms<double> q;
  SpringTerms<double> t;
  maccepa_torque_terms(k_, b_, c_, x2, s, c, inv_l, q, t);
  m.torque = t.torque;
  m.stiffness = t.stiffness;
  if (order == MapOrder::kValue) return;
  maccepa_stiffness_gradient(s, c, inv_l, q, t);
  m.torque_gradient << t.torque_dx1, t.torque_dx2;
  m.stiffness_gradient << t.stiffness_dx1, t.stiffness_dx2;
  if (order == MapOrder::kGradient) return;
  const double g = q.g, kg = q.kg;
  const double inv_l7 = q.inv_l5 * inv_l * inv_l;
  const double u3 = g * s * q.inv_l3 + 9.0 * g * g * s * c * q.inv_l5 - 15.0 * g * g * g * s * s * s * inv_l7;
  const double w3 = -c * q.u - 3.0 * s * q.u1 + 3.0 * c * q.u2 + s * u3;
  m.torque_hessian << t.stiffness_dx1, kg * q.w1,
                      kg * q.w1, 0.0;
  m.stiffness_hessian << kg * (-c + q.beta * w3), kg * q.w2,
                         kg * q.w2, 0.0;
}

}  // namespace sotvsa::vsa
