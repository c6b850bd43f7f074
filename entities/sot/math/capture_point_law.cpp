#include "sot/math/capture_point_law.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sotvsa::sot {

void CapturePointLaw::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v))
      throw std::invalid_argument(std::string("capture-point law: ") + name + " must be positive and finite, got " +
                                  std::to_string(v));
  };
  positive(omega, "omega");
  positive(gain, "gain");
  positive(gravity, "gravity");
  if (!(mass >= 0) || !std::isfinite(mass))
    throw std::invalid_argument("capture-point law: mass must be >= 0 and finite (0: no angular momentum term), got " +
                                std::to_string(mass));
  if (!(kp_z >= 0) || !(kd_z >= 0) || !std::isfinite(kp_z) || !std::isfinite(kd_z))
    throw std::invalid_argument("capture-point law: kp_z and kd_z must be >= 0 and finite, got " +
                                std::to_string(kp_z) + ", " + std::to_string(kd_z));
  for (int i = 0; i < 2; ++i)
    if (!(support_min(i) <= support_max(i)) || !std::isfinite(support_min(i)) || !std::isfinite(support_max(i)))
      throw std::invalid_argument(std::string("capture-point law: the support box is empty or not finite along ") +
                                  (i == 0 ? "x" : "y") + " (min " + std::to_string(support_min(i)) + ", max " +
                                  std::to_string(support_max(i)) + ")");
}

void capture_point_com_acceleration(const CapturePointLaw& law, const Eigen::Vector3d& c, const Eigen::Vector3d& c_dot,
                                    const Eigen::Vector3d& c_ref, CapturePointCommand& out,
                                    const Eigen::Vector3d& L_dot_ref) {
  const double w = law.omega;
  // L' / (m z) = L' omega^2 / (m g): the acceleration that keeps the CoP put while L' is made
  const double per_moment = law.mass > 0 ? w * w / (law.mass * law.gravity) : 0.0;
  const double momentum_term[2] = {-per_moment * L_dot_ref(1), per_moment * L_dot_ref(0)};
  out.saturated = false;
  for (int i = 0; i < 2; ++i) {
    const double xi = c(i) + c_dot(i) / w;
    const double p_star = xi + law.gain / w * (xi - c_ref(i));
    // the CoP the feet can give: the box is the support (less the caller's margins)
    const double p = std::min(std::max(p_star, law.support_min(i)), law.support_max(i));
    out.saturated = out.saturated || p != p_star;
    out.capture_point(i) = xi;
    out.cop(i) = p;
    out.ddc(i) = w * w * (c(i) - p) + momentum_term[i];
  }
  out.ddc(2) = law.kp_z * (c_ref(2) - c(2)) - law.kd_z * c_dot(2);
}

}  // namespace sotvsa::sot
