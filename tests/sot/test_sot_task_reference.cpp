// Task references: the SO(3) log map against the exponential (Rodrigues, through Eigen's
// AngleAxis) at every angle including near 0 and pi, the frame error's decoupling, and the
// PD law by its definition.
#include "sot/math/task_reference.hpp"

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace sotvsa::sot {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d random_axis(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Vector3d(n(rng), n(rng), n(rng)).normalized();
}

TEST(TaskReference, LogInvertsTheExponentialAtEveryAngle) {
  std::mt19937 rng(1);
  double worst = 0;
  for (double theta : {0.0, 1e-12, 1e-9, 1e-6, 1e-3, 0.3, 1.0, 2.0, 3.0, M_PI - 1e-3, M_PI - 1e-6, M_PI - 1e-9}) {
    for (int k = 0; k < 50; ++k) {
      const Vector3d w = theta * random_axis(rng);
      const Matrix3d R = Eigen::AngleAxisd(theta, theta > 0 ? w.normalized() : Vector3d::UnitX()).toRotationMatrix();
      const Vector3d l = log_so3(R);
      worst = std::max(worst, (exp_so3(l) - R).norm());
      // |log| <= pi, and the same vector where the axis is defined (theta < pi)
      EXPECT_LE(l.norm(), M_PI + 1e-12);
      if (theta > 0 && theta < M_PI - 1e-4) worst = std::max(worst, (l - w).norm());
    }
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(TaskReference, OrientationErrorIsTheWorldRotationFromTheCurrentToTheReference) {
  std::mt19937 rng(2);
  for (int k = 0; k < 100; ++k) {
    const Matrix3d R = exp_so3(2.0 * random_axis(rng));
    const Vector3d w = 0.7 * random_axis(rng);
    const Matrix3d R_ref = exp_so3(w) * R;  // rotate R by w about world axes
    EXPECT_LT((orientation_error(R_ref, R) - w).norm(), 1e-12);
  }
}

TEST(TaskReference, FrameErrorDecouplesTranslationAndRotation) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity(), T_ref = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = exp_so3(Vector3d(0.1, -0.2, 0.3));
  T.topRightCorner<3, 1>() = Vector3d(1, 2, 3);
  T_ref.topLeftCorner<3, 3>() = exp_so3(Vector3d(0, 0, 0.4)) * T.topLeftCorner<3, 3>();
  T_ref.topRightCorner<3, 1>() = Vector3d(1.5, 2, 2);
  const auto e = frame_error(T_ref, T);
  EXPECT_LT((e.head<3>() - Vector3d(0.5, 0, -1)).norm(), 1e-15);
  EXPECT_LT((e.tail<3>() - Vector3d(0, 0, 0.4)).norm(), 1e-12);
}

TEST(TaskReference, PdAccelerationIsFeedForwardPlusStiffnessPlusDamping) {
  Eigen::VectorXd a(3), e(3), vr(3), v(3), out(3);
  a << 1, 2, 3;
  e << 0.1, -0.2, 0.3;
  vr << 0.5, 0, 0;
  v << 0, 0.5, 1;
  pd_acceleration(a, e, vr, v, 100.0, 20.0, out);
  Eigen::VectorXd expected(3);
  expected << 1 + 10 + 10, 2 - 20 - 10, 3 + 30 - 20;
  EXPECT_LT((out - expected).norm(), 1e-12);
}

// Closed loop: the double integrator xdd = e* with critical gains converges to the
// reference (the rotation case through the log map), a check that the signs close the loop.
TEST(TaskReference, TheOrientationPdLawDrivesADoubleIntegratorToTheReference) {
  Matrix3d R = exp_so3(Vector3d(1.0, -0.5, 2.0));
  const Matrix3d R_ref = exp_so3(Vector3d(-0.3, 0.2, 0.1));
  Vector3d w = Vector3d::Zero();
  const double kp = 100, kd = 20, dt = 1e-3;
  Eigen::VectorXd out(3);
  for (int k = 0; k < 3000; ++k) {
    pd_acceleration(Eigen::VectorXd::Zero(3), orientation_error(R_ref, R), Eigen::VectorXd::Zero(3), w, kp, kd, out);
    w += dt * out;
    R = exp_so3(dt * w) * R;  // world angular velocity
  }
  EXPECT_LT(orientation_error(R_ref, R).norm(), 1e-6);
}

}  // namespace
}  // namespace sotvsa::sot
