// Kinematics: placements, Jacobians and drifts, checked against finite differences of
// forward kinematics (moving q along each velocity direction with integrate, so that the
// free flyer is handled on its manifold).
#include <gtest/gtest.h>

#include "dynamics/math/center_of_mass.hpp"
#include "dynamics/math/configuration.hpp"
#include "dynamics/math/jacobian.hpp"
#include "dynamics/math/kinematics.hpp"
#include "robots.hpp"

namespace sotvsa::dynamics::test {
namespace {

constexpr double kH = 1e-6;  // finite-difference step (central differences: error ~h^2)

using KinematicsOn = RobotTest;
SOTVSA_ON_ROBOTS(KinematicsOn);

// q (+) t e_k
Eigen::VectorXd moved(const Model& m, const Eigen::VectorXd& q, int k, double t) {
  Eigen::VectorXd dv = Eigen::VectorXd::Zero(m.nv), out(m.nq);
  dv[k] = t;
  integrate(m, q, dv, out);
  return out;
}
Eigen::VectorXd moved_along(const Model& m, const Eigen::VectorXd& q,
                            const Eigen::VectorXd& v, double t) {
  Eigen::VectorXd out(m.nq);
  integrate(m, q, v * t, out);
  return out;
}

Transform frame_at(const Model& m, Data& d, const Eigen::VectorXd& q, int frame) {
  forward_kinematics(m, d, q);
  return update_frame_placement(m, d, frame);
}

TEST_P(KinematicsOn, LocalFrameJacobianMatchesFiniteDifferencesOfPlacements) {
  randomize();
  Eigen::MatrixXd J(6, model->nv);
  double worst = 0.0;
  for (int f = 1; f < model->nframes(); ++f) {
    compute_frame_jacobian(*model, *data, q, f, ReferenceFrame::local, J);
    const Transform M0 = frame_at(*model, *data, q, f);
    for (int k = 0; k < model->nv; ++k) {
      const Transform Mp = frame_at(*model, *data, moved(*model, q, k, kH), f);
      const Transform Mm = frame_at(*model, *data, moved(*model, q, k, -kH), f);
      const Vector6 fd =
          (log6(M0.inverse_times(Mp)).vector() - log6(M0.inverse_times(Mm)).vector()) /
          (2 * kH);
      worst = std::max(worst, (fd - J.col(k)).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst, 1e-7);
}

TEST_P(KinematicsOn, WorldAlignedFrameJacobianMatchesFiniteDifferencesOfPositionAndRotation) {
  randomize();
  Eigen::MatrixXd J(6, model->nv);
  double worst = 0.0;
  for (int f = 1; f < model->nframes(); ++f) {
    compute_joint_jacobians(*model, *data, q);
    frame_jacobian(*model, *data, f, ReferenceFrame::local_world_aligned, J);
    const Transform M0 = frame_at(*model, *data, q, f);
    for (int k = 0; k < model->nv; ++k) {
      const Transform Mp = frame_at(*model, *data, moved(*model, q, k, kH), f);
      const Transform Mm = frame_at(*model, *data, moved(*model, q, k, -kH), f);
      const Vector3 dp = (Mp.p - Mm.p) / (2 * kH);
      // World-axes rotation increment: R(q + h) R(q)' = exp([w h]x).
      const Vector3 wp = log6(Transform{Mp.R * M0.R.transpose(), Vector3::Zero()}).ang;
      const Vector3 wm = log6(Transform{Mm.R * M0.R.transpose(), Vector3::Zero()}).ang;
      const Vector3 dw = (wp - wm) / (2 * kH);
      worst = std::max(worst, (dp - J.col(k).head<3>()).cwiseAbs().maxCoeff());
      worst = std::max(worst, (dw - J.col(k).tail<3>()).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst, 1e-7);
}

TEST_P(KinematicsOn, FrameVelocityEqualsJacobianTimesVelocity) {
  randomize();
  forward_kinematics(*model, *data, q, v);
  compute_joint_jacobians(*model, *data, q);
  Eigen::MatrixXd J(6, model->nv);
  for (int f = 0; f < model->nframes(); ++f) {
    for (const auto ref : {ReferenceFrame::local, ReferenceFrame::local_world_aligned}) {
      frame_jacobian(*model, *data, f, ref, J);
      const Vector6 Jv = J * v;
      EXPECT_LT((Jv - frame_velocity(*model, *data, f, ref).vector()).norm(), 1e-12)
          << model->frames[f].name;
    }
  }
}

TEST_P(KinematicsOn, AllJointJacobiansGiveTheSameFrameJacobianAsOneFrameAtATime) {
  randomize();
  Eigen::MatrixXd J1(6, model->nv), J2(6, model->nv);
  for (int f = 0; f < model->nframes(); ++f) {
    compute_joint_jacobians(*model, *data, q);
    frame_jacobian(*model, *data, f, ReferenceFrame::local, J1);
    Data fresh(*model);
    compute_frame_jacobian(*model, fresh, q, f, ReferenceFrame::local, J2);
    EXPECT_LT((J1 - J2).norm(), 1e-13);
  }
}

TEST_P(KinematicsOn, WorldAlignedJacobianDriftMatchesFiniteDifferencesOfJacobianTimesVelocity) {
  randomize();
  Eigen::MatrixXd Jp(6, model->nv), Jm(6, model->nv);
  double worst = 0.0, scale = 0.0;
  for (int f = 1; f < model->nframes(); ++f) {
    const Vector6 drift =
        frame_jacobian_drift(*model, *data, q, v, f, ReferenceFrame::local_world_aligned)
            .vector();
    compute_frame_jacobian(*model, *data, moved_along(*model, q, v, kH), f,
                           ReferenceFrame::local_world_aligned, Jp);
    compute_frame_jacobian(*model, *data, moved_along(*model, q, v, -kH), f,
                           ReferenceFrame::local_world_aligned, Jm);
    const Vector6 fd = (Jp - Jm) * v / (2 * kH);
    worst = std::max(worst, (fd - drift).cwiseAbs().maxCoeff());
    scale = std::max(scale, drift.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(scale, 0.1);  // a real test: the drift is not trivially zero
  EXPECT_LT(worst, 1e-6);
}

TEST_P(KinematicsOn, LocalJacobianDerivativeIsTheSpatialPartOfTheClassicalDrift) {
  // d/dt (J_local v) is the frame's spatial acceleration; the classical one adds w x v.
  randomize();
  Eigen::MatrixXd Jp(6, model->nv), Jm(6, model->nv);
  double worst = 0.0;
  for (int f = 1; f < model->nframes(); ++f) {
    forward_kinematics(*model, *data, q, v);
    const Motion vf = frame_velocity(*model, *data, f, ReferenceFrame::local);
    Motion drift = frame_jacobian_drift(*model, *data, q, v, f, ReferenceFrame::local);
    drift.lin -= vf.ang.cross(vf.lin);
    compute_frame_jacobian(*model, *data, moved_along(*model, q, v, kH), f,
                           ReferenceFrame::local, Jp);
    compute_frame_jacobian(*model, *data, moved_along(*model, q, v, -kH), f,
                           ReferenceFrame::local, Jm);
    const Vector6 fd = (Jp - Jm) * v / (2 * kH);
    worst = std::max(worst, (fd - drift.vector()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-6);
}

TEST_P(KinematicsOn, CenterOfMassJacobianMatchesFiniteDifferencesOfCenterOfMass) {
  randomize();
  const Matrix3x Jcom = jacobian_center_of_mass(*model, *data, q);
  const Vector3 com = data->com;
  EXPECT_LT((com - center_of_mass(*model, *data, q)).norm(), 1e-14);
  double worst = 0.0;
  for (int k = 0; k < model->nv; ++k) {
    const Vector3 cp = center_of_mass(*model, *data, moved(*model, q, k, kH));
    const Vector3 cm = center_of_mass(*model, *data, moved(*model, q, k, -kH));
    worst = std::max(worst, ((cp - cm) / (2 * kH) - Jcom.col(k)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-8);
}

TEST_P(KinematicsOn, CenterOfMassVelocityEqualsJacobianTimesVelocity) {
  randomize();
  const Matrix3x Jcom = jacobian_center_of_mass(*model, *data, q);
  center_of_mass(*model, *data, q, v, a);
  EXPECT_LT((Jcom * v - data->vcom).norm(), 1e-12);
}

TEST_P(KinematicsOn, CenterOfMassDriftMatchesFiniteDifferencesOfJacobianTimesVelocity) {
  randomize();
  const Vector3 drift = center_of_mass_drift(*model, *data, q, v);
  const Matrix3x Jp = jacobian_center_of_mass(*model, *data, moved_along(*model, q, v, kH));
  const Matrix3x Jm = jacobian_center_of_mass(*model, *data, moved_along(*model, q, v, -kH));
  const Vector3 fd = (Jp - Jm) * v / (2 * kH);
  EXPECT_GT(drift.norm(), 1e-2);
  EXPECT_LT((fd - drift).cwiseAbs().maxCoeff(), 1e-7);
}

TEST_P(KinematicsOn, CenterOfMassAccelerationIsDriftPlusJacobianTimesAcceleration) {
  randomize();
  const Matrix3x Jcom = jacobian_center_of_mass(*model, *data, q);
  const Vector3 drift = center_of_mass_drift(*model, *data, q, v);
  center_of_mass(*model, *data, q, v, a);
  EXPECT_LT((data->acom - (drift + Jcom * a)).norm(), 1e-12);
}

// --- the humanoid's geometry, from robot.md ---

TEST(HumanoidGeometry, HalfSittingPutsBothSolesFlatOnTheGround) {
  const Model model = load_urdf(humanoid_path());
  Data data(model);
  const Eigen::VectorXd q = load_urdf_posture(humanoid_path(), model, "half_sitting");
  forward_kinematics(model, data, q);
  update_frame_placements(model, data);
  for (const char* sole : {"r_sole", "l_sole"}) {
    const Transform& M = data.oMf[model.frame_id(sole)];
    EXPECT_NEAR(M.p.z(), 0.0, 1e-6) << sole;  // robot.md gives the waist height to 1e-6 m
    EXPECT_LT((M.R - Matrix3::Identity()).norm(), 1e-6) << sole;
  }
}

TEST(HumanoidGeometry, StandingStraightTheHeadTopIsAt1539mAboveTheSoles) {
  const Model model = load_urdf(humanoid_path());
  Data data(model);
  Eigen::VectorXd q = neutral(model);
  forward_kinematics(model, data, q);
  update_frame_placements(model, data);
  const double top = data.oMf[model.frame_id("head_top")].p.z();
  const double sole = data.oMf[model.frame_id("r_sole")].p.z();
  EXPECT_NEAR(top - sole, 1.539, 1e-9);
}

TEST(HumanoidGeometry, EachSoleHasFourCornerContactFramesInTheSolePlane) {
  const Model model = load_urdf(humanoid_path());
  Data data(model);
  forward_kinematics(model, data, neutral(model));
  update_frame_placements(model, data);
  for (const std::string side : {"r", "l"}) {
    const Transform& sole = data.oMf[model.frame_id(side + "_sole")];
    for (const char* c : {"front_left", "front_right", "back_left", "back_right"}) {
      const Transform& M = data.oMf[model.frame_id(side + "_sole_" + c)];
      EXPECT_NEAR(M.p.z(), sole.p.z(), 1e-12);
      EXPECT_GT((M.p - sole.p).norm(), 0.05);
    }
  }
}

}  // namespace
}  // namespace sotvsa::dynamics::test
