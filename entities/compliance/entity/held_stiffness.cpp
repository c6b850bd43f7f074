#include "held_stiffness.hpp"

#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/sea_model.hpp"
#include "vsa/math/vsa_problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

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

std::unique_ptr<vsa::ActuatorModel> default_actuator_model(const std::string& name) {
  if (name == "AwAS") return std::make_unique<vsa::AwasModel>();
  if (name == "MACCEPA") return std::make_unique<vsa::MaccepaModel>();
  if (name == "SEA") return std::make_unique<vsa::SeaModel>();
  throw std::invalid_argument("unknown actuator model '" + name + "' (give AwAS, MACCEPA or SEA)");
}

}  // namespace sotvsa::compliance
