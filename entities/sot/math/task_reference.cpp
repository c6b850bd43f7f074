#include "sot/math/task_reference.hpp"

#include <Eigen/Geometry>

#include <cmath>

namespace sotvsa::sot {

Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  // The antisymmetric part gives sin(theta) axis, the trace cos(theta): atan2 of both is
  // accurate at every angle (acos of the trace alone is not near 0 and pi).
  const Eigen::Vector3d s(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // 2 sin(theta) axis
  const double sin2 = s.norm();
  const double cos2 = R.trace() - 1.0;  // 2 cos(theta)
  const double theta = std::atan2(sin2, cos2);
  if (sin2 < 1e-8 && cos2 > 0) {
    // theta ~ 0: theta / (2 sin theta) = 1/2 (1 + theta^2 / 6 + ...)
    return 0.5 * (1.0 + theta * theta / 6.0) * s;
  }
  if (cos2 < 0 && sin2 < 1e-3) {
    // theta ~ pi: the axis from the symmetric part, R + R' = 2 cos(theta) I + 2 (1 - cos) a a',
    // its sign from the (small) antisymmetric part.
    const Eigen::Matrix3d S = 0.5 * (R + R.transpose()) - std::cos(theta) * Eigen::Matrix3d::Identity();
    Eigen::Index k = 0;
    S.diagonal().maxCoeff(&k);
    Eigen::Vector3d axis = S.col(k) / std::sqrt(S(k, k) > 0 ? S(k, k) : 1.0);
    axis.normalize();
    if (axis.dot(s) < 0) axis = -axis;
    return theta * axis;
  }
  return (theta / sin2) * s;
}

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  if (theta < 1e-12) {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    R(0, 1) = -w.z(); R(1, 0) = w.z();
    R(0, 2) = w.y();  R(2, 0) = -w.y();
    R(1, 2) = -w.x(); R(2, 1) = w.x();
    return R;
  }
  return Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
}

Eigen::Vector3d orientation_error(const Eigen::Matrix3d& R_ref, const Eigen::Matrix3d& R) {
  return log_so3(R_ref * R.transpose());
}

Eigen::Matrix<double, 6, 1> frame_error(const Eigen::Matrix4d& T_ref, const Eigen::Matrix4d& T) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = T_ref.topRightCorner<3, 1>() - T.topRightCorner<3, 1>();
  e.tail<3>() = orientation_error(T_ref.topLeftCorner<3, 3>(), T.topLeftCorner<3, 3>());
  return e;
}

void pd_acceleration(const Eigen::Ref<const Eigen::VectorXd>& a_ref,
                     const Eigen::Ref<const Eigen::VectorXd>& position_error,
                     const Eigen::Ref<const Eigen::VectorXd>& v_ref, const Eigen::Ref<const Eigen::VectorXd>& v,
                     double kp, double kd, Eigen::Ref<Eigen::VectorXd> out) {
  out = a_ref + kp * position_error + kd * (v_ref - v);
}

}  // namespace sotvsa::sot
