#include "held_stiffness.hpp"

#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/sea_model.hpp"
#include "vsa/math/vsa_problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace sotvsa::compliance {

HeldStiffness held_stiffness(const vsa::ActuatorModel& model, double barrier_margin) {
  vsa::VsaProblem problem(model, 1e-4);
  vsa::VsaCostWeights w;
  if (barrier_margin >= 0) w.barrier_margin = barrier_margin;
  problem.set_weights(w);
  const vsa::BarrierMargins& m = problem.margins();
  const double x2_lo = m.state_free_min[1], x2_hi = m.state_free_max[1];
  HeldStiffness h{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                  std::min(m.state_free_max[0], -m.state_free_min[0])};
  // sampled, as vsa's stiffness_range(): the models are monotonic in x2, the samples do
  // not assume it
  constexpr int kSamples = 33;
  for (int i = 0; i < kSamples; ++i) {
    const double x2 = x2_lo + (x2_hi - x2_lo) * i / (kSamples - 1);
    const double k = model.stiffness(0.0, x2);
    h.K_min = std::min(h.K_min, k);
    h.K_max = std::max(h.K_max, k);
  }
  return h;
}

TorqueAtDeflection torque_at_deflection(const vsa::ActuatorModel& model, double d) {
  if (!(d > 0) || !std::isfinite(d))
    throw std::invalid_argument("the deflection for " + std::string(model.name()) + "'s torque bound must be finite and > 0, got " +
                                std::to_string(d));
  const vsa::ActuatorLimits& l = model.limits();
  const double x2_mid = 0.5 * (l.x2_min + l.x2_max);
  const double K_lo = model.stiffness(0.0, l.x2_min), K_hi = model.stiffness(0.0, l.x2_max);
  const double t_lo = model.torque(d, l.x2_min), t_hi = model.torque(d, l.x2_max), t_mid = model.torque(d, x2_mid);
  if (!(std::abs(K_hi - K_lo) > 1e-12 * std::max(std::abs(K_hi), std::abs(K_lo)))) {
    const double K0 = model.stiffness(0.0, x2_mid);  // a stiffness x2 does not set
    if (!(K0 > 0)) throw std::invalid_argument(std::string(model.name()) + " has no stiffness at zero deflection");
    return {0.0, t_mid / K0};
  }
  TorqueAtDeflection c;
  c.slope = (t_hi - t_lo) / (K_hi - K_lo);
  c.offset = t_lo - c.slope * K_lo;
  const double fit = c.offset + c.slope * model.stiffness(0.0, x2_mid);
  if (!(std::abs(fit - t_mid) <= 1e-9 * std::max(std::abs(t_hi), std::abs(t_lo))) || !(c.slope > 0))
    throw std::invalid_argument(std::string(model.name()) + "'s torque at deflection " + std::to_string(d) +
                                " rad is not affine in its stiffness at zero deflection (mid-range " + std::to_string(t_mid) +
                                " N m against " + std::to_string(fit) + "): give deflection_max without actuators for the "
                                "linear bound");
  return c;
}

std::unique_ptr<vsa::ActuatorModel> default_actuator_model(const std::string& name) {
  if (name == "AwAS") return std::make_unique<vsa::AwasModel>();
  if (name == "MACCEPA") return std::make_unique<vsa::MaccepaModel>();
  if (name == "SEA") return std::make_unique<vsa::SeaModel>();
  throw std::invalid_argument("unknown actuator model '" + name + "' (give AwAS, MACCEPA or SEA)");
}

}  // namespace sotvsa::compliance
