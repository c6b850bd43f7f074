#include "sot/math/linear_inverted_pendulum.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace sotvsa::sot {
namespace {

void require_positive(double v, const char* what) {
  if (!(v > 0) || !std::isfinite(v))
    throw std::invalid_argument(std::string("linear inverted pendulum: ") + what + " must be positive and finite, got " +
                                std::to_string(v));
}

}  // namespace

double LinearInvertedPendulum::omega() const {
  require_positive(com_height, "com_height");
  require_positive(gravity, "gravity");
  return std::sqrt(gravity / com_height);
}

double capture_point(double c, double c_dot, double omega) { return c + c_dot / omega; }

double capture_point_after_push(const LinearInvertedPendulum& lip, double xi0_minus_p, double force,
                                double duration) {
  require_positive(lip.mass, "mass");
  const double w = lip.omega();
  // xi' = w xi + F / (m w) (relative to p): xi(T) = e^{wT} xi0 + F / (m w^2) (e^{wT} - 1)
  const double grow = std::exp(w * duration);
  return grow * xi0_minus_p + force / (lip.mass * w * w) * (grow - 1.0);
}

double lip_push_bound(const LinearInvertedPendulum& lip, double edge_distance, double duration) {
  require_positive(lip.mass, "mass");
  require_positive(duration, "duration");
  if (!(edge_distance >= 0) || !std::isfinite(edge_distance))
    throw std::invalid_argument("linear inverted pendulum: edge_distance must be >= 0 and finite, got " +
                                std::to_string(edge_distance));
  const double w = lip.omega();
  // -expm1(-wT) = 1 - e^{-wT}, accurate for a short push
  return lip.mass * lip.gravity * edge_distance / (lip.com_height * -std::expm1(-w * duration));
}

}  // namespace sotvsa::sot
