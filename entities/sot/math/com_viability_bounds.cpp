#include "sot/math/com_viability_bounds.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace sotvsa::sot {

void ComViabilityBounds::validate() const {
  if (!(omega > 0) || !std::isfinite(omega)) throw std::invalid_argument("omega must be > 0 and finite, got " + std::to_string(omega));
  if (!(horizon > 0) || !std::isfinite(horizon))
    throw std::invalid_argument("horizon must be > 0 and finite, got " + std::to_string(horizon));
  if (!(margin >= 0) || !std::isfinite(margin)) throw std::invalid_argument("margin must be >= 0 and finite, got " + std::to_string(margin));
  for (int k = 0; k < 2; ++k) {
    if (!std::isfinite(support_min[k]) || !std::isfinite(support_max[k]))
      throw std::invalid_argument("the support box must be finite");
    // lo' <= hi': the bounds can never cross
    if (!(support_min[k] + margin <= support_max[k] - margin))
      throw std::invalid_argument(std::string("a margin of ") + std::to_string(margin) + " m leaves no box along " +
                                  (k == 0 ? "x" : "y") + " (support [" + std::to_string(support_min[k]) + ", " +
                                  std::to_string(support_max[k]) + "])");
  }
}

void ComViabilityBounds::compute(const Eigen::Ref<const Eigen::VectorXd>& c, const Eigen::Ref<const Eigen::VectorXd>& c_dot,
                                 ComViability& out) const {
  const double inf = std::numeric_limits<double>::infinity();
  const double K = slope();
  const double w2 = omega * omega;
  out.viable = true;
  for (int k = 0; k < 2; ++k) {
    const double lo = support_min[k] + margin, hi = support_max[k] - margin;
    out.capture_point[k] = c[k] + c_dot[k] / omega;
    // where xi lands after h if the acceleration is 0
    const double drift = c[k] + (horizon + 1.0 / omega) * c_dot[k];
    double lower = (lo - drift) / K, upper = (hi - drift) / K;
    // The hardest accelerations a CoP inside the box gives: omega^2 (c - p), p at an edge.
    const double hardest_down = w2 * (c[k] - support_max[k]), hardest_up = w2 * (c[k] - support_min[k]);
    // Past saving toward hi: the fastest return a CoP in the box gives (the far edge), and
    // no lower end; continuous where the state stops being viable (there upper = hardest).
    if (upper < hardest_down) {
      upper = hardest_down;
      lower = -inf;
      out.viable = false;
    } else if (lower > hardest_up) {  // past saving toward lo
      lower = hardest_up;
      upper = inf;
      out.viable = false;
    }
    out.lower[k] = lower;
    out.upper[k] = upper;
  }
}

}  // namespace sotvsa::sot
