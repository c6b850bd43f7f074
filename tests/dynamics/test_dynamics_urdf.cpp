// URDF loading: what the models become (bodies, frames, limits, order), and the readable
// error each kind of bad file gets.
#include <pthread.h>

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "dynamics/math/configuration.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/urdf.hpp"
#include "robots.hpp"

namespace sotvsa::dynamics::test {
namespace {

// The message of the UrdfError that loading xml throws ("" if none).
std::string load_error(const std::string& xml) {
  try {
    load_urdf_string(xml, RootJoint::free_flyer, "<test>");
  } catch (const UrdfError& e) {
    return e.what();
  }
  return "";
}

void expect_error(const std::string& xml, const std::vector<std::string>& words) {
  const std::string msg = load_error(xml);
  ASSERT_FALSE(msg.empty()) << "no error for:\n" << xml;
  for (const auto& w : words)
    EXPECT_NE(msg.find(w), std::string::npos) << "'" << w << "' missing in: " << msg;
}

std::string robot(const std::string& body) { return "<robot name=\"r\">" + body + "</robot>"; }
std::string link(const std::string& name) { return "<link name=\"" + name + "\"/>"; }
std::string joint(const std::string& name, const std::string& parent, const std::string& child,
                  const std::string& type = "fixed") {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent +
         "\"/><child link=\"" + child + "\"/><axis xyz=\"0 0 1\"/>" +
         "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>";
}
std::string inertial_link(const std::string& name, const std::string& mass,
                          const std::string& ixx, const std::string& iyy,
                          const std::string& izz, const std::string& ixy = "0") {
  return "<link name=\"" + name + "\"><inertial><mass value=\"" + mass + "\"/><inertia ixx=\"" +
         ixx + "\" ixy=\"" + ixy + "\" ixz=\"0\" iyy=\"" + iyy + "\" iyz=\"0\" izz=\"" + izz +
         "\"/></inertial></link>";
}

// --- errors ---

TEST(UrdfErrors, MissingFileNamesThePath) {
  try {
    load_urdf("/nonexistent/robot.urdf");
    FAIL() << "no error";
  } catch (const UrdfError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cannot be opened"), std::string::npos);
  }
}

TEST(UrdfErrors, FileThatIsNotXmlIsRejected) {
  expect_error("this is not xml <<<", {"not valid XML"});
}

TEST(UrdfErrors, XmlThatIsNotAUrdfIsRejected) {
  expect_error("<sdf version=\"1.6\"><model name=\"x\"/></sdf>", {"not a URDF", "<sdf>"});
}

TEST(UrdfErrors, RobotWithoutLinksHasNoRoot) {
  expect_error(robot(""), {"no <link>", "no root"});
}

TEST(UrdfErrors, RobotWhoseLinksAreAllChildrenHasNoRootAndALoop) {
  expect_error(robot(link("a") + link("b") + joint("ab", "a", "b") + joint("ba", "b", "a")),
               {"no root link", "loop"});
}

TEST(UrdfErrors, TwoRootLinksAreRejectedByName) {
  expect_error(robot(link("a") + link("b") + link("c") + joint("ab", "a", "b")),
               {"2 root links", "'a'", "'c'"});
}

TEST(UrdfErrors, LinkWithTwoParentJointsIsALoop) {
  expect_error(robot(link("root") + link("a") + link("b") + joint("j1", "root", "a") +
                     joint("j2", "a", "b") + joint("j3", "b", "a")),
               {"'a'", "two joints", "'j1'", "'j3'", "loop"});
}

TEST(UrdfErrors, JointNamingAnUndefinedLinkIsRejected) {
  expect_error(robot(link("root") + joint("j", "root", "ghost")), {"'j'", "'ghost'", "not defined"});
}

TEST(UrdfErrors, NegativeMassNamesTheLink) {
  expect_error(robot(link("root") + inertial_link("arm", "-1", "1", "1", "1") +
                     joint("j", "root", "arm", "revolute")),
               {"link 'arm'", "negative mass"});
}

// urdfdom reads an unparsable mass or inertia as no inertia at all: without the check
// the link silently weighed nothing (found by a review).
TEST(UrdfErrors, ANonFiniteMassOrInertiaNamesTheLinkAndTheValue) {
  expect_error(robot(link("root") + inertial_link("arm", "nan", "1", "1", "1") + joint("j", "root", "arm", "revolute")),
               {"link 'arm'", "<mass value=\"nan\">", "not a finite number"});
  expect_error(robot(link("root") + inertial_link("arm", "1", "inf", "1", "1") + joint("j", "root", "arm", "revolute")),
               {"link 'arm'", "<inertia ixx=\"inf\">", "not a finite number"});
}

TEST(UrdfErrors, JointLimitsTheWrongWayRoundNameTheJoint) {
  expect_error(robot(link("root") + link("arm") +
                     "<joint name=\"j\" type=\"revolute\"><parent link=\"root\"/><child link=\"arm\"/>"
                     "<axis xyz=\"0 0 1\"/><limit lower=\"1\" upper=\"-1\" effort=\"1\" velocity=\"1\"/></joint>"),
               {"joint 'j'", "lower limit", "above its upper limit"});
}

TEST(UrdfErrors, ALinkNameUsedTwiceIsNamed) {
  expect_error(robot(link("root") + link("root")), {"uses the link name 'root' twice"});
}

// "universe" is the world's frame: a link of that name would shadow it in frame lookups,
// behind a fixed joint as behind a moving one.
TEST(UrdfErrors, ALinkNamedAfterTheWorldFrameIsRefused) {
  for (const std::string type : {"fixed", "revolute"}) {
    expect_error(robot(inertial_link("root", "1", "0.1", "0.1", "0.1") + inertial_link("universe", "1", "0.1", "0.1", "0.1") +
                       joint("j", "root", "universe", type)),
                 {"link name 'universe' is used twice"});
  }
}

TEST(UrdfErrors, InertiaNotPositiveSemiDefiniteNamesTheLink) {
  expect_error(robot(link("root") + inertial_link("arm", "1", "0.1", "0.1", "-0.05") +
                     joint("j", "root", "arm", "revolute")),
               {"link 'arm'", "not positive semi-definite"});
}

TEST(UrdfErrors, InertiaViolatingTheTriangleInequalityNamesTheLink) {
  // Principal moments 0.1, 0.1, 0.5: 0.1 + 0.1 < 0.5, no mass distribution has them.
  expect_error(robot(link("root") + inertial_link("arm", "1", "0.1", "0.1", "0.5") +
                     joint("j", "root", "arm", "revolute")),
               {"link 'arm'", "triangle inequality"});
}

TEST(UrdfErrors, UnsupportedJointTypeIsNamed) {
  expect_error(robot(link("root") + link("a") + joint("float", "root", "a", "floating")),
               {"'float'", "'floating'", "not supported"});
}

TEST(UrdfErrors, ZeroJointAxisIsRejected) {
  std::string j = joint("j", "root", "a", "revolute");
  j.replace(j.find("0 0 1"), 5, "0 0 0");
  expect_error(robot(link("root") + link("a") + j), {"'j'", "zero axis"});
}

// --- what a good file becomes ---

TEST(UrdfModel, PlaceholderInertiaWithNegligibleMassIsDroppedAndRecorded) {
  const Model m = load_urdf_string(
      robot(inertial_link("base", "1e-6", "1e-6", "1e-6", "1e-6", "1e-6") +
            inertial_link("a", "1", "0.1", "0.1", "0.1") + joint("j", "base", "a", "revolute")));
  ASSERT_EQ(m.dropped_inertias.size(), 1u);
  EXPECT_EQ(m.dropped_inertias[0], "base");
  EXPECT_DOUBLE_EQ(m.total_mass, 1.0);
}

TEST(UrdfModel, PointMassWithZeroRotationalInertiaIsAccepted) {
  const Model m = load_urdf_string(robot(link("root") + inertial_link("bob", "1.3", "0", "0", "0") +
                                         joint("j", "root", "bob", "revolute")));
  EXPECT_TRUE(m.dropped_inertias.empty());
  EXPECT_DOUBLE_EQ(m.total_mass, 1.3);
}

TEST(UrdfModel, FixedJointsMergeTheChildIntoItsParentAndKeepItAsAFrame) {
  const Model m = load_urdf_string(
      robot(inertial_link("root", "1", "0.1", "0.1", "0.1") + inertial_link("tool", "2", "0.1", "0.1", "0.1") +
            "<joint name=\"f\" type=\"fixed\"><parent link=\"root\"/><child link=\"tool\"/>"
            "<origin xyz=\"0 0 0.5\"/></joint>"));
  EXPECT_EQ(m.nbodies(), 2);  // world + the free-flying root with the tool merged in
  EXPECT_DOUBLE_EQ(m.bodies[1].inertia.m, 3.0);
  EXPECT_NEAR(m.bodies[1].inertia.com().z(), 2.0 * 0.5 / 3.0, 1e-15);
  const Frame& tool = m.frames[m.frame_id("tool")];
  EXPECT_EQ(tool.body, 1);
  EXPECT_NEAR(tool.placement.p.z(), 0.5, 1e-15);
}

// A long chain, alternately revolute and fixed joints (each fixed child a frame of its
// own), loaded on a thread with a 256 KiB stack: the loader's tree walks must not recurse
// once per link (a recursive walk took about 300 bytes of stack per link and crashed on a
// 20 000-joint URDF; here 4000 links would need 1.2 MB). At q = 0 every link is 0.1 m above
// its parent, so the tip frame is at z = 0.1 per joint.
TEST(UrdfModel, ALongChainLoadsWithoutRecursingPerLink) {
  constexpr int kLinks = 4000;
  std::string xml;
  for (int i = 0; i <= kLinks; ++i) xml += inertial_link("l" + std::to_string(i), "1", "0.01", "0.01", "0.01");
  for (int i = 0; i < kLinks; ++i) {
    const std::string type = i % 2 == 0 ? "revolute" : "fixed";
    xml += "<joint name=\"j" + std::to_string(i) + "\" type=\"" + type + "\"><parent link=\"l" + std::to_string(i) +
           "\"/><child link=\"l" + std::to_string(i + 1) + "\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 1 0\"/>" +
           "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>";
  }
  struct Job {
    std::string xml;
    Model model;
    std::string error;
  } job{robot(xml), {}, {}};
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  ASSERT_EQ(pthread_attr_setstacksize(&attr, 256 * 1024), 0);
  pthread_t thread;
  const auto run = [](void* p) -> void* {
    auto* j = static_cast<Job*>(p);
    try {
      j->model = load_urdf_string(j->xml, RootJoint::fixed, "<chain>");
    } catch (const std::exception& e) {
      j->error = e.what();
    }
    return nullptr;
  };
  ASSERT_EQ(pthread_create(&thread, &attr, run, &job), 0);
  pthread_join(thread, nullptr);
  pthread_attr_destroy(&attr);
  ASSERT_EQ(job.error, "");
  const Model& m = job.model;
  EXPECT_EQ(m.nv, kLinks / 2);
  EXPECT_EQ(m.nbodies(), kLinks / 2 + 1);
  Data d(m);
  forward_kinematics(m, d, neutral(m));
  update_frame_placements(m, d);
  EXPECT_NEAR(d.oMf[m.frame_id("l" + std::to_string(kLinks))].p.z(), 0.1 * kLinks, 1e-9);
  // The bodies are in depth-first order with their parents before them.
  for (int i = 1; i < m.nbodies(); ++i) EXPECT_EQ(m.bodies[i].parent, i - 1);
}

// Which joints move no inertia: root (1 kg) -j1-> a (massless) -j2-> b (1 kg), and
// root -j3-> c (massless leaf) -j4 (fixed)-> d (massless). j1 moves b through j2, so only
// j3 (whose subtree, c with d merged in, has nothing) is listed. A kinematic model loads.
TEST(UrdfModel, JointsThatMoveNoInertiaAreListed) {
  const Model m = load_urdf_string(
      robot(inertial_link("root", "1", "0.1", "0.1", "0.1") + link("a") + inertial_link("b", "1", "0.1", "0.1", "0.1") +
            link("c") + link("d") + joint("j1", "root", "a", "revolute") + joint("j2", "a", "b", "revolute") +
            joint("j3", "root", "c", "revolute") + joint("j4", "c", "d", "fixed")),
      RootJoint::fixed);
  EXPECT_EQ(m.joints_moving_no_inertia(), std::vector<std::string>{"j3"});
  const Model arm = load_urdf_string(robot(link("root") + link("w") + joint("wheel", "root", "w", "continuous")),
                                     RootJoint::fixed);
  EXPECT_EQ(arm.joints_moving_no_inertia(), std::vector<std::string>{"wheel"});
  EXPECT_TRUE(load_urdf(humanoid_path()).joints_moving_no_inertia().empty());
  // A point mass on a revolute joint's axis has no inertia about it: listed; off the axis
  // (0.1 m away) it has m r^2 = 0.01: not listed. Along a prismatic joint it moves its mass.
  const auto point_mass_on = [&](const std::string& type, const std::string& xyz) {
    const std::string point = "<link name=\"p\"><inertial><origin xyz=\"" + xyz +
                              "\"/><mass value=\"1\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" "
                              "iyz=\"0\" izz=\"0\"/></inertial></link>";
    return load_urdf_string(robot(inertial_link("root", "1", "0.1", "0.1", "0.1") + point + joint("j", "root", "p", type)),
                            RootJoint::fixed)
        .joints_moving_no_inertia();
  };
  EXPECT_EQ(point_mass_on("revolute", "0 0 0.3"), std::vector<std::string>{"j"});  // on the z axis
  EXPECT_TRUE(point_mass_on("revolute", "0.1 0 0").empty());
  EXPECT_TRUE(point_mass_on("prismatic", "0 0 0.3").empty());
}

TEST(UrdfModel, ContinuousJointHasNoPositionLimits) {
  const Model m = load_urdf_string(robot(link("root") + link("w") +
                                         joint("wheel", "root", "w", "continuous")),
                                   RootJoint::fixed);
  EXPECT_EQ(m.nq, 1);
  EXPECT_TRUE(std::isinf(m.lower_position[0]) && std::isinf(m.upper_position[0]));
}

TEST(UrdfModel, PrismaticJointSlidesAlongItsAxis) {
  std::string j = joint("slide", "root", "s", "prismatic");
  j.replace(j.find("0 0 1"), 5, "0 1 0");
  const Model m = load_urdf_string(robot(link("root") + link("s") + j), RootJoint::fixed);
  Data d(m);
  Eigen::VectorXd q(1);
  q << 0.3;
  forward_kinematics(m, d, q);
  const Transform& M = update_frame_placement(m, d, m.frame_id("s"));
  EXPECT_LT((M.p - Vector3(0, 0.3, 0)).norm(), 1e-15);
  EXPECT_LT((M.R - Matrix3::Identity()).norm(), 1e-15);
}

TEST(UrdfModel, RevoluteJointAboutATiltedAxisRotatesTheLinkFrameAboutThatAxis) {
  std::string j = joint("tilt", "root", "a", "revolute");
  j.replace(j.find("0 0 1"), 5, "1 1 0");  // normalised by the loader
  const Model m = load_urdf_string(robot(link("root") + link("a") + j), RootJoint::fixed);
  Data d(m);
  Eigen::VectorXd q(1);
  q << 0.6;
  forward_kinematics(m, d, q);
  const Transform& M = update_frame_placement(m, d, m.frame_id("a"));
  const Matrix3 expected = Eigen::AngleAxisd(0.6, Vector3(1, 1, 0).normalized()).toRotationMatrix();
  EXPECT_LT((M.R - expected).norm(), 1e-15);
}

TEST(UrdfModel, AddedFrameIsPlacedRelativeToItsParentFrame) {
  Model m = load_urdf(humanoid_path());
  const Transform offset{Matrix3::Identity(), Vector3(0.05, 0.0, 0.0)};
  const int f = m.add_frame("r_toe", "r_sole", offset);
  Data d(m);
  forward_kinematics(m, d, neutral(m));
  update_frame_placements(m, d);
  const Transform expected = d.oMf[m.frame_id("r_sole")] * offset;
  EXPECT_LT((d.oMf[f].p - expected.p).norm(), 1e-15);
  EXPECT_THROW(m.add_frame("r_toe", "r_sole", offset), std::invalid_argument);
  EXPECT_THROW(m.add_frame("x", "no_such_frame", offset), std::out_of_range);
}

TEST(UrdfModel, IcubHasAFreeFlyerAnd32JointsAndItsPlaceholderBaseInertiaIsDropped) {
  const Model m = load_urdf(icub_path());
  EXPECT_EQ(m.nq, 39);
  EXPECT_EQ(m.nv, 38);
  EXPECT_EQ(m.nbodies(), 1 + 1 + 32);
  ASSERT_EQ(m.dropped_inertias.size(), 1u);
  EXPECT_EQ(m.dropped_inertias[0], "base_link");
  // Sum of the URDF's link masses without the 1e-6 kg placeholder.
  EXPECT_NEAR(m.total_mass, 28.34687, 1e-5);
  // Feet soles are frames of the ankle-roll bodies (l_foot is fixed to l_ankle_2).
  EXPECT_EQ(m.frames[m.frame_id("l_sole")].body, m.body_id("l_ankle_2"));
}

TEST(UrdfModel, IcubWithFixedBaseHas32Dofs) {
  const Model m = load_urdf(icub_path(), RootJoint::fixed);
  EXPECT_EQ(m.nq, 32);
  EXPECT_EQ(m.nv, 32);
}

TEST(HumanoidModel, HasAFreeFlyerAndThirtyJointsInTheOrderOfRobotMd) {
  const Model m = load_urdf(humanoid_path());
  EXPECT_EQ(m.nq, 37);
  EXPECT_EQ(m.nv, 36);
  const std::vector<std::string> expected = {
      "root_joint",
      "r_hip_yaw", "r_hip_roll", "r_hip_pitch", "r_knee", "r_ankle_pitch", "r_ankle_roll",
      "l_hip_yaw", "l_hip_roll", "l_hip_pitch", "l_knee", "l_ankle_pitch", "l_ankle_roll",
      "chest_yaw", "chest_pitch", "head_yaw", "head_pitch",
      "r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow", "r_wrist_yaw",
      "r_wrist_pitch", "r_hand",
      "l_shoulder_pitch", "l_shoulder_roll", "l_shoulder_yaw", "l_elbow", "l_wrist_yaw",
      "l_wrist_pitch", "l_hand"};
  EXPECT_EQ(m.joint_names(), expected);
}

TEST(HumanoidModel, Weighs58Kg) {
  const Model m = load_urdf(humanoid_path());
  EXPECT_NEAR(m.total_mass, 58.0, 1e-9);
  EXPECT_TRUE(m.dropped_inertias.empty());
}

TEST(HumanoidModel, JointLimitsAreRobotMdsWithTheLeftSideMirrored) {
  const Model m = load_urdf(humanoid_path());
  auto limits = [&](const std::string& joint) {
    for (const auto& b : m.bodies)
      if (b.joint_name == joint)
        return std::pair{m.lower_position[b.idx_q], m.upper_position[b.idx_q]};
    ADD_FAILURE() << joint;
    return std::pair{0.0, 0.0};
  };
  EXPECT_EQ(limits("r_knee"), std::pair(-0.035, 2.618));
  EXPECT_EQ(limits("l_knee"), std::pair(-0.035, 2.618));
  EXPECT_EQ(limits("r_hip_roll"), std::pair(-0.611, 0.349));
  EXPECT_EQ(limits("l_hip_roll"), std::pair(-0.349, 0.611));
  EXPECT_EQ(limits("r_shoulder_roll"), std::pair(-1.658, 0.175));
  EXPECT_EQ(limits("l_shoulder_roll"), std::pair(-0.175, 1.658));
  EXPECT_EQ(limits("chest_pitch"), std::pair(-0.087, 1.047));
}

TEST(HumanoidModel, HalfSittingPostureIsReadFromTheUrdf) {
  const Model m = load_urdf(humanoid_path());
  const Eigen::VectorXd q = load_urdf_posture(humanoid_path(), m, "half_sitting");
  EXPECT_NEAR(q[2], 0.648702, 1e-12);
  EXPECT_EQ(q[6], 1.0);
  const Body& knee = m.bodies[m.body_id("r_shank")];
  EXPECT_EQ(knee.joint_name, "r_knee");
  EXPECT_NEAR(q[knee.idx_q], 0.872665, 1e-12);
  EXPECT_THROW(load_urdf_posture(humanoid_path(), m, "no_such_posture"), UrdfError);
}

TEST(HumanoidModel, HasHandFramesAndSoleFrames) {
  const Model m = load_urdf(humanoid_path());
  for (const char* f : {"r_sole", "l_sole", "r_hand_frame", "l_hand_frame", "head_top",
                        "r_sole_front_left", "l_sole_back_right"})
    EXPECT_TRUE(m.has_frame(f)) << f;
}

}  // namespace
}  // namespace sotvsa::dynamics::test
