#include "vsa/math/maccepa_model.hpp"

#include "vsa/math/fast_trig.hpp"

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
  limits_.x1_rate_max = 6.0;
  limits_.x2_rate_max = 0.1;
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
  const double g = b_ * c_;
  const double kg = k_ * g;
  const double beta = x2 - (c_ - b_);
  const double inv_l = 1.0 / std::sqrt(b_ * b_ + c_ * c_ - 2.0 * g * c);
  const double inv_l3 = inv_l * inv_l * inv_l;
  // u = 1/L and its derivatives in a (dL/da = g s / L).
  const double u = inv_l;
  const double u1 = -g * s * inv_l3;
  const double inv_l5 = inv_l3 * inv_l * inv_l;
  const double u2 = -g * c * inv_l3 + 3.0 * g * g * s * s * inv_l5;
  // w = s u and its derivatives.
  const double w = s * u;
  const double w1 = c * u + s * u1;
  const double w2 = -s * u + 2.0 * c * u1 + s * u2;
  m.torque = kg * (s + beta * w);
  m.stiffness = kg * (c + beta * w1);
  if (order == MapOrder::kValue) return;
  const double tau_aa = kg * (-s + beta * w2);
  m.torque_gradient[0] = m.stiffness;
  m.torque_gradient[1] = kg * w;
  m.stiffness_gradient[0] = tau_aa;
  m.stiffness_gradient[1] = kg * w1;
  if (order == MapOrder::kGradient) return;
  const double inv_l7 = inv_l5 * inv_l * inv_l;
  const double u3 = g * s * inv_l3 + 9.0 * g * g * s * c * inv_l5 - 15.0 * g * g * g * s * s * s * inv_l7;
  const double w3 = -c * u - 3.0 * s * u1 + 3.0 * c * u2 + s * u3;
  m.torque_hessian << tau_aa, kg * w1,
                      kg * w1, 0.0;
  m.stiffness_hessian << kg * (-c + beta * w3), kg * w2,
                         kg * w2, 0.0;
}

}  // namespace sotvsa::vsa
