#include "stiffness_reference.hpp"

#include "sotvsa/kernel/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sotvsa::vsa {

StiffnessRange stiffness_range(const ActuatorModel& model) {
  const ActuatorLimits& l = model.limits();
  StiffnessRange r{INFINITY, -INFINITY};
  constexpr int kSamples = 33;
  for (int i = 0; i < kSamples; ++i) {
    const double x2 = l.x2_min + (l.x2_max - l.x2_min) * i / (kSamples - 1);
    const double k = model.stiffness(0.0, x2);
    r.min = std::min(r.min, k);
    r.max = std::max(r.max, k);
  }
  return r;
}

void check_stiffness_references(const Eigen::VectorXd& K, const std::vector<const ActuatorModel*>& models,
                                const std::string& input) {
  std::string refused;
  for (Eigen::Index j = 0; j < K.size() && j < static_cast<Eigen::Index>(models.size()); ++j) {
    if (std::isnan(K[j])) continue;
    const ActuatorModel& m = *models[static_cast<std::size_t>(j)];
    const StiffnessRange r = stiffness_range(m);
    const double slack = 1e-9 * std::max(1.0, std::abs(r.max));  // a range of one value (SEA) is reachable
    if (K[j] >= r.min - slack && K[j] <= r.max + slack) continue;
    char line[200];
    std::snprintf(line, sizeof line, "joint %ld (%s) asks %g N m/rad, outside its range [%.4g, %.4g]",
                  static_cast<long>(j), std::string(m.name()).c_str(), K[j], r.min, r.max);
    refused += (refused.empty() ? "" : "; ") + std::string(line);
  }
  if (!refused.empty())
    throw Error("cannot set " + input + ": " + refused, input,
                "give each joint a stiffness in its range, or NaN for a free stiffness");
}

}  // namespace sotvsa::vsa
