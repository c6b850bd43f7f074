#include "sot/math/jacobi_svd.hpp"

#include <Eigen/Jacobi>

#include <cmath>
#include <limits>

namespace sotvsa::sot {

int one_sided_jacobi_svd(Eigen::Ref<Eigen::MatrixXd> XV, Eigen::Ref<Eigen::MatrixXd> V,
                         Eigen::Ref<Eigen::VectorXd> sigma, int max_sweeps) {
  const Eigen::Index n = XV.cols();
  V.setIdentity();
  // Two columns count as orthogonal when |x_p' x_q| <= tol |x_p| |x_q|. Columns below
  // `floor` (rounding noise of the whole matrix) are left alone: rotating noise against
  // noise changes nothing that matters and can cost many sweeps.
  const double eps = std::numeric_limits<double>::epsilon();
  const double tol = eps * std::sqrt(static_cast<double>(XV.rows() > 0 ? XV.rows() : 1));
  const double floor = eps * eps * XV.squaredNorm();
  int sweep = 0;
  for (; sweep < max_sweeps; ++sweep) {
    bool rotated = false;
    for (Eigen::Index p = 0; p + 1 < n; ++p) {
      for (Eigen::Index q = p + 1; q < n; ++q) {
        const double alpha = XV.col(p).squaredNorm();
        const double beta = XV.col(q).squaredNorm();
        if (alpha <= floor || beta <= floor) continue;
        const double gamma = XV.col(p).dot(XV.col(q));
        if (std::abs(gamma) <= tol * std::sqrt(alpha * beta)) continue;
        rotated = true;
        // The rotation that diagonalises [alpha gamma; gamma beta] (Golub and Van Loan
        // 8.6.3), taking the smaller angle for stability.
        const double zeta = (beta - alpha) / (2.0 * gamma);
        const double t = std::copysign(1.0, zeta) / (std::abs(zeta) + std::sqrt(1.0 + zeta * zeta));
        const double c = 1.0 / std::sqrt(1.0 + t * t);
        const double s = c * t;
        // x_p <- c x_p - s x_q, x_q <- s x_p + c x_q (Eigen's plane rotation, vectorised)
        const Eigen::JacobiRotation<double> rotation(c, s);
        XV.applyOnTheRight(p, q, rotation);
        V.applyOnTheRight(p, q, rotation);
      }
    }
    if (!rotated) break;
  }
  for (Eigen::Index k = 0; k < n; ++k) sigma(k) = XV.col(k).norm();
  return sweep;
}

}  // namespace sotvsa::sot
