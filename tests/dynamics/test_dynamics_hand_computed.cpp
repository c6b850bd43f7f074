// Hand-computed cases: a single pendulum and a two-link planar arm, whose M, b and g are
// known in closed form (e.g. Spong, Hutchinson, Vidyasagar, "Robot Modeling and Control",
// sec. 7.4). The models are small URDFs written here, so the loader is exercised too.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "dynamics/math/aba.hpp"
#include "dynamics/math/center_of_mass.hpp"
#include "dynamics/math/crba.hpp"
#include "dynamics/math/energy.hpp"
#include "dynamics/math/rnea.hpp"
#include "dynamics/math/urdf.hpp"

namespace sotvsa::dynamics::test {
namespace {

constexpr double kG = 9.81;

// A pendulum about the y axis, its CoM l below the pivot, inertia Ic about its CoM.
constexpr double kM = 2.0, kL = 0.5, kIc = 0.03;
const std::string kPendulum = R"(<robot name="pendulum">
  <link name="base"/>
  <link name="bob">
    <inertial><mass value="2.0"/><origin xyz="0 0 -0.5"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="pivot" type="continuous">
    <parent link="base"/><child link="bob"/><axis xyz="0 1 0"/>
  </joint>
</robot>)";

TEST(Pendulum, MassMatrixIsInertiaAboutThePivot) {
  const Model m = load_urdf_string(kPendulum, RootJoint::fixed);
  Data d(m);
  Eigen::VectorXd q(1);
  q << 0.7;
  EXPECT_NEAR(crba(m, d, q)(0, 0), kIc + kM * kL * kL, 1e-14);
}

TEST(Pendulum, GravityTorqueIsMglSinTheta) {
  const Model m = load_urdf_string(kPendulum, RootJoint::fixed);
  Data d(m);
  for (const double th : {-2.0, -0.3, 0.0, 0.9, 3.0}) {
    Eigen::VectorXd q(1);
    q << th;
    // Rotating about +y by th takes the bob from (0, 0, -l) to (-l sin th, 0, -l cos th).
    EXPECT_NEAR(generalized_gravity(m, d, q)[0], kM * kG * kL * std::sin(th), 1e-13);
  }
}

TEST(Pendulum, RneaIsInertiaTimesAccelerationPlusGravityWhateverTheVelocity) {
  const Model m = load_urdf_string(kPendulum, RootJoint::fixed);
  Data d(m);
  Eigen::VectorXd q(1), v(1), a(1);
  q << 0.4;
  v << 3.0;  // no Coriolis term for a single joint
  a << -1.5;
  EXPECT_NEAR(rnea(m, d, q, v, a)[0],
              (kIc + kM * kL * kL) * a[0] + kM * kG * kL * std::sin(q[0]), 1e-12);
}

TEST(Pendulum, AbaGivesTheUnforcedPendulumAcceleration) {
  const Model m = load_urdf_string(kPendulum, RootJoint::fixed);
  Data d(m);
  Eigen::VectorXd q(1), v(1), tau(1);
  q << 1.1;
  v << -2.0;
  tau << 0.0;
  EXPECT_NEAR(aba(m, d, q, v, tau)[0],
              -kM * kG * kL * std::sin(q[0]) / (kIc + kM * kL * kL), 1e-12);
}

TEST(Pendulum, EnergiesAreHalfInertiaOmegaSquaredAndMinusMglCosTheta) {
  const Model m = load_urdf_string(kPendulum, RootJoint::fixed);
  Data d(m);
  Eigen::VectorXd q(1), v(1);
  q << 0.8;
  v << 1.7;
  EXPECT_NEAR(kinetic_energy(m, d, q, v), 0.5 * (kIc + kM * kL * kL) * v[0] * v[0], 1e-13);
  EXPECT_NEAR(potential_energy(m, d, q), -kM * kG * kL * std::cos(q[0]), 1e-13);
}

// Two links in the x-y plane, joints about z, links along x, gravity along -y: Spong's
// planar elbow arm with q1 from the x axis and q2 relative.
constexpr double m1 = 1.5, m2 = 0.8, l1 = 0.6, lc1 = 0.25, lc2 = 0.2, I1 = 0.05, I2 = 0.02;
const std::string kArm = R"(<robot name="arm">
  <link name="base"/>
  <link name="link1">
    <inertial><mass value="1.5"/><origin xyz="0.25 0 0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial>
  </link>
  <link name="link2">
    <inertial><mass value="0.8"/><origin xyz="0.2 0 0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="link1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="0.6 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="20" velocity="5"/>
  </joint>
</robot>)";

struct ArmCase {
  Model m = load_urdf_string(kArm, RootJoint::fixed);
  ArmCase() { m.gravity = Vector3(0, -kG, 0); }
};

Eigen::Matrix2d arm_mass_matrix(double q2) {
  const double c2 = std::cos(q2);
  Eigen::Matrix2d M;
  M(0, 0) = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * c2) + I1 + I2;
  M(0, 1) = M(1, 0) = m2 * (lc2 * lc2 + l1 * lc2 * c2) + I2;
  M(1, 1) = m2 * lc2 * lc2 + I2;
  return M;
}

TEST(TwoLinkArm, MassMatrixMatchesTheClosedForm) {
  ArmCase c;
  Data d(c.m);
  for (const double q2 : {-2.5, -0.4, 0.0, 1.2, 2.9}) {
    Eigen::VectorXd q(2);
    q << 0.3, q2;
    EXPECT_LT((crba(c.m, d, q) - arm_mass_matrix(q2)).cwiseAbs().maxCoeff(), 1e-14) << q2;
  }
}

TEST(TwoLinkArm, CoriolisAndCentrifugalTermsMatchTheClosedForm) {
  ArmCase c;
  c.m.gravity.setZero();
  Data d(c.m);
  Eigen::VectorXd q(2), v(2);
  q << -0.7, 1.1;
  v << 1.3, -2.1;
  const double h = -m2 * l1 * lc2 * std::sin(q[1]);
  Eigen::Vector2d b;
  b << h * (2 * v[0] * v[1] + v[1] * v[1]), -h * v[0] * v[0];
  EXPECT_LT((nonlinear_effects(c.m, d, q, v) - b).cwiseAbs().maxCoeff(), 1e-13);
}

TEST(TwoLinkArm, GravityTorquesMatchTheClosedForm) {
  ArmCase c;
  Data d(c.m);
  Eigen::VectorXd q(2);
  q << 0.9, -0.5;
  Eigen::Vector2d g;
  g << (m1 * lc1 + m2 * l1) * kG * std::cos(q[0]) + m2 * lc2 * kG * std::cos(q[0] + q[1]),
      m2 * lc2 * kG * std::cos(q[0] + q[1]);
  EXPECT_LT((generalized_gravity(c.m, d, q) - g).cwiseAbs().maxCoeff(), 1e-13);
}

TEST(TwoLinkArm, CenterOfMassIsTheMassWeightedMeanOfTheLinkCenters) {
  ArmCase c;
  Data d(c.m);
  Eigen::VectorXd q(2);
  q << 0.4, 0.8;
  const Vector3 c1(lc1 * std::cos(q[0]), lc1 * std::sin(q[0]), 0);
  const Vector3 c2(l1 * std::cos(q[0]) + lc2 * std::cos(q[0] + q[1]),
                   l1 * std::sin(q[0]) + lc2 * std::sin(q[0] + q[1]), 0);
  EXPECT_LT((center_of_mass(c.m, d, q) - (m1 * c1 + m2 * c2) / (m1 + m2)).norm(), 1e-15);
}

TEST(TwoLinkArm, LimitsAreReadFromTheUrdf) {
  ArmCase c;
  EXPECT_EQ(c.m.lower_position[0], -3.0);
  EXPECT_EQ(c.m.upper_position[1], 3.0);
  EXPECT_EQ(c.m.effort_limit[0], 50.0);
  EXPECT_EQ(c.m.effort_limit[1], 20.0);
  EXPECT_EQ(c.m.velocity_limit[1], 5.0);
}

}  // namespace
}  // namespace sotvsa::dynamics::test
