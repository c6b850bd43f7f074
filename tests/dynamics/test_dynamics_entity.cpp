// The RobotDynamics entity's model options: the inertia policy (a warning, or
// strict_inertia's refusal), the armature (parameter and command) reaching its signals,
// and the joint name -> index commands. (Its signals against the math layer and their
// laziness: tests/scenarios/test_robot_dynamics_entity.cpp.)
#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "dynamics/math/crba.hpp"
#include "dynamics/math/data.hpp"
#include "dynamics/math/urdf.hpp"
#include "robot_dynamics_graph.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using sotvsa::Value;
namespace dyn = sotvsa::dynamics;

const std::string& kHrp2 = dyn::test::kHrp2Urdf;

// No model loaded: each test sets the options that come before the urdf.
struct Robot : dyn::test::RobotDynamicsGraph {
  std::string call(const std::string& command, const std::string& arg = "") {
    const auto r = arg.empty() ? e->call(command, {}) : e->call(command, {Value(arg)});
    return std::get<std::string>(*r);
  }
  std::int64_t index(const std::string& command, const std::string& joint) {
    return std::get<std::int64_t>(*e->call(command, {Value(joint)}));
  }
};

// The talos- and romeo-like file: a gripper motor link 2.5 % short of the triangle
// inequality, a shoulder link 80 % short.
std::string write_nonphysical_urdf() {
  const std::string path = ::testing::TempDir() + "/dynamics_entity_nonphysical.urdf";
  std::ofstream(path) << R"(<robot name="r">
  <link name="torso"><inertial><mass value="10"/><inertia ixx="0.3" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.3"/></inertial></link>
  <link name="gripper_motor"><inertial><mass value="0.2"/><inertia ixx="0.014" ixy="0" ixz="0" iyy="0.025" iyz="0" izz="0.04"/></inertial></link>
  <link name="shoulder"><inertial><mass value="1.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.05"/></inertial></link>
  <joint name="grip" type="continuous"><parent link="torso"/><child link="gripper_motor"/><axis xyz="0 0 1"/></joint>
  <joint name="shoulder_pitch" type="continuous"><parent link="torso"/><child link="shoulder"/><axis xyz="0 0 1"/></joint>
</robot>)";
  return path;
}

TEST(RobotDynamicsEntity, InertiasViolatingTheTriangleInequalityLoadWithOneWarningNamingEveryLink) {
  Robot r;
  r.e->set_parameter("urdf", Value(write_nonphysical_urdf()));
  const std::string w = r.call("warnings");
  EXPECT_EQ(w.find('\n'), std::string::npos) << "one warning: " << w;
  for (const char* word : {"'gripper_motor'", "2.5 %", "'shoulder'", "80 %", "triangle inequality"})
    EXPECT_NE(w.find(word), std::string::npos) << "'" << word << "' missing in: " << w;
  EXPECT_EQ(r.read<MatrixXd>("M", 0).rows(), 6 + 2);
}

TEST(RobotDynamicsEntity, StrictInertiaRefusesTheFileNamingEveryLinkAndKeepsTheModel) {
  Robot r;
  const std::string path = write_nonphysical_urdf();
  r.e->set_parameter("urdf", Value(path));
  try {
    r.e->set_parameter("strict_inertia", Value(true));  // reloads the file, strictly
    FAIL() << "strict_inertia accepted the file";
  } catch (const sotvsa::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'gripper_motor'"), std::string::npos) << what;
    EXPECT_NE(what.find("'shoulder'"), std::string::npos) << what;
  }
  EXPECT_EQ(std::get<bool>(r.e->get_parameter("strict_inertia")), false);
  EXPECT_EQ(r.read<MatrixXd>("M", 0).rows(), 8) << "the model loaded before is kept";
  // Set first, it refuses the file at its first load.
  Robot strict;
  strict.e->set_parameter("strict_inertia", Value(true));
  EXPECT_THROW(strict.e->set_parameter("urdf", Value(path)), sotvsa::Error);
  strict.e->set_parameter("urdf", Value(kHrp2));
  EXPECT_EQ(strict.call("warnings"), "");
}

// set_armature("r_knee", 0.5) adds 0.5 to M at the knee's diagonal entry and 0.5 dv to
// its tau; nothing else moves. The vector parameter reads it back and sets all at once.
TEST(RobotDynamicsEntity, TheArmatureReachesMAndTauByJointNameOrAsAVector) {
  Robot r;
  r.e->set_parameter("urdf", Value(kHrp2));
  const int nv = 36;
  const VectorXd dv = VectorXd::LinSpaced(nv, 1, 2);
  r.g.set_constant(r.g.signal("robot.dv"), Value(dv));
  const MatrixXd M0 = r.read<MatrixXd>("M", 0);
  const VectorXd tau0 = r.read<VectorXd>("tau", 0);
  EXPECT_TRUE(std::get<VectorXd>(r.e->get_parameter("armature")).isZero(0.0));
  r.e->call("set_armature", {Value(std::string("r_knee")), Value(0.5)});
  const std::int64_t knee = r.index("idx_v", "r_knee");
  MatrixXd dM = r.read<MatrixXd>("M", 1) - M0;
  EXPECT_NEAR(dM(knee, knee), 0.5, 1e-14);
  dM(knee, knee) = 0.0;
  EXPECT_LT(dM.cwiseAbs().maxCoeff(), 1e-14);
  VectorXd dtau = r.read<VectorXd>("tau", 1) - tau0;
  EXPECT_NEAR(dtau[knee], 0.5 * dv[knee], 1e-12);
  dtau[knee] = 0.0;
  EXPECT_LT(dtau.cwiseAbs().maxCoeff(), 1e-12);
  VectorXd a = std::get<VectorXd>(r.e->get_parameter("armature"));
  EXPECT_EQ(a[knee], 0.5);
  // All at once, from an independent model: M = crba without armature + diag.
  a.setConstant(0.2);
  a.head<6>().setZero();
  r.e->set_parameter("armature", Value(a));
  const dyn::Model model = dyn::load_urdf(kHrp2);
  dyn::Data data(model);
  const VectorXd q = std::get<VectorXd>(r.g.signal("robot.q").value_at(2));
  const MatrixXd expected = dyn::crba(model, data, q) + MatrixXd(a.asDiagonal());
  EXPECT_LT((r.read<MatrixXd>("M", 2) - expected).cwiseAbs().maxCoeff(), 1e-13);
  // Refused values name the parameter and keep the armature.
  EXPECT_THROW(r.e->set_parameter("armature", Value(VectorXd(VectorXd::Ones(3)))), sotvsa::Error);
  VectorXd negative = a;
  negative[10] = -1.0;
  EXPECT_THROW(r.e->set_parameter("armature", Value(negative)), sotvsa::Error);
  EXPECT_THROW(r.e->call("set_armature", {Value(std::string("r_kneee")), Value(0.5)}), sotvsa::Error);
  EXPECT_EQ(std::get<VectorXd>(r.e->get_parameter("armature")), a);
  EXPECT_LT((r.read<MatrixXd>("M", 3) - expected).cwiseAbs().maxCoeff(), 1e-13);
}

// A reload (here: the same robot with a fixed base, 6 dofs fewer) keeps each joint's
// armature by name.
TEST(RobotDynamicsEntity, AReloadKeepsTheArmatureOfEachJointByName) {
  Robot r;
  r.e->set_parameter("urdf", Value(kHrp2));
  r.e->call("set_armature", {Value(std::string("l_elbow")), Value(0.3)});
  const std::int64_t before = r.index("idx_v", "l_elbow");
  r.e->set_parameter("free_flyer", Value(false));
  const std::int64_t after = r.index("idx_v", "l_elbow");
  EXPECT_EQ(after, before - 6);
  const VectorXd a = std::get<VectorXd>(r.e->get_parameter("armature"));
  ASSERT_EQ(a.size(), 30);
  EXPECT_EQ(a[after], 0.3);
  EXPECT_EQ(a.sum(), 0.3);
}

// A file's rotor inertias (Drake's transmission extension) load with it; a reload takes
// the new file's, except where the armature was set here, which is kept.
TEST(RobotDynamicsEntity, AReloadTakesTheFilesArmatureUnlessItWasSetHere) {
  const std::string dir = ::testing::TempDir();
  const std::string pendulum = R"(<robot name="p"><link name="base"/>
  <link name="bob"><inertial><mass value="2"/><origin xyz="0 0 -0.5"/><inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.01"/></inertial></link>
  <joint name="pivot" type="continuous"><parent link="base"/><child link="bob"/><axis xyz="0 1 0"/></joint>)";
  const std::string geared = dir + "/dynamics_entity_geared.urdf", plain = dir + "/dynamics_entity_plain.urdf";
  std::ofstream(geared) << pendulum
                        << R"(<transmission name="t"><joint name="pivot"/><actuator name="m"><drake:rotor_inertia value="7e-4"/>
    <drake:gear_ratio value="10"/></actuator></transmission></robot>)";
  std::ofstream(plain) << pendulum << "</robot>";
  Robot r;
  r.e->set_parameter("free_flyer", Value(false));
  auto armature = [&] { return std::get<VectorXd>(r.e->get_parameter("armature"))[0]; };
  r.e->set_parameter("urdf", Value(geared));
  EXPECT_NEAR(armature(), 0.07, 1e-15);
  r.e->set_parameter("urdf", Value(plain));
  EXPECT_EQ(armature(), 0.0) << "the plain file has no rotor, and none was set here";
  r.e->call("set_armature", {Value(std::string("pivot")), Value(0.3)});
  r.e->set_parameter("urdf", Value(geared));
  EXPECT_EQ(armature(), 0.3) << "set here, kept over the file's";
  EXPECT_NEAR(r.read<MatrixXd>("M", 0)(0, 0), 0.03 + 2 * 0.25 + 0.3, 1e-14);
}

TEST(RobotDynamicsEntity, JointNamesMapToTheirQAndVIndices) {
  Robot r;
  r.e->set_parameter("urdf", Value(kHrp2));
  const dyn::Model model = dyn::load_urdf(kHrp2);
  std::string names;
  for (const auto& j : model.joint_indices()) {
    names += (names.empty() ? "" : " ") + j.name;
    EXPECT_EQ(r.index("idx_q", j.name), j.idx_q) << j.name;
    EXPECT_EQ(r.index("idx_v", j.name), j.idx_v) << j.name;
  }
  EXPECT_EQ(r.call("joints"), names);
  EXPECT_EQ(r.index("idx_q", "r_hip_yaw"), 7);  // after the free flyer's 7
  EXPECT_EQ(r.index("idx_v", "r_hip_yaw"), 6);
  try {
    r.index("idx_v", "r_sole");
    FAIL();
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no joint named 'r_sole'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("robot:joints()"), std::string::npos) << e.what();
  }
}

}  // namespace
