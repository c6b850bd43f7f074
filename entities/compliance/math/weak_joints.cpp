#include "compliance/math/weak_joints.hpp"

#include <algorithm>
#include <cmath>

namespace sotvsa::compliance {

namespace {
double reach(const Eigen::MatrixXd& Cv, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, Eigen::Index j) {
  const double range = hi[j] - lo[j];
  return Cv.col(j).norm() * (std::isfinite(range) ? range : 1.0);
}
}  // namespace

int drop_weak_joints(Eigen::MatrixXd& Cv, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                     double threshold) noexcept {
  if (!(threshold > 0)) return 0;
  double strongest = 0;
  for (Eigen::Index j = 0; j < Cv.cols(); ++j) strongest = std::max(strongest, reach(Cv, lo, hi, j));
  int dropped = 0;
  for (Eigen::Index j = 0; j < Cv.cols(); ++j) {
    if (Cv.col(j).squaredNorm() == 0 || reach(Cv, lo, hi, j) >= threshold * strongest) continue;
    Cv.col(j).setZero();
    ++dropped;
  }
  return dropped;
}

}  // namespace sotvsa::compliance
