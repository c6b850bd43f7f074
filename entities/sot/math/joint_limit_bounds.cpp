#include "sot/math/joint_limit_bounds.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sotvsa::sot {

double acceleration_toward_limit(double d, double s, double a_max, double dt) {
  if (std::isinf(d)) return std::numeric_limits<double>::infinity();
  // With x held for dt: d1 = d - s dt - x dt^2 / 2 ahead, speed s1 = s + x dt. The next
  // state is safe iff d1 >= 0 and (s1 <= 0, or s1^2 <= 2 a d1: it can still stop).
  const double a = a_max;
  const double position = 2.0 * (d - s * dt) / (dt * dt);  // d1 = 0
  const double reverse = -s / dt;                          // s1 = 0
  // Every x up to min(position, reverse) ends inside, moving away or at rest.
  const double away = std::min(position, reverse);
  // Beyond it, s1 > 0: the larger root of (s + x dt)^2 = 2 a (d - s dt - x dt^2 / 2),
  // x = (-(2 s dt + a dt^2) + dt sqrt(a^2 dt^2 - 4 a s dt + 8 a d)) / (2 dt^2), if it is.
  const double discriminant = a * a * dt * dt - 4.0 * a * s * dt + 8.0 * a * d;
  double best = away;
  if (discriminant >= 0.0) {
    const double stoppable = (-(2.0 * s * dt + a * dt * dt) + dt * std::sqrt(discriminant)) / (2.0 * dt * dt);
    best = std::max(best, stoppable);
  }
  // Below -a_max the joint cannot follow: the hardest brake is the best it can do.
  return std::max(best, -a_max);
}

void JointLimitBounds::compute(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v,
                               Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const {
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    // Past a limit the distance is 0: the bound lets it go no further.
    upper[j] = acceleration_toward_limit(std::max(0.0, q_max[j] - q[j]), v[j], a_max[j], dt);
    lower[j] = -acceleration_toward_limit(std::max(0.0, q[j] - q_min[j]), -v[j], a_max[j], dt);
  }
}

}  // namespace sotvsa::sot
