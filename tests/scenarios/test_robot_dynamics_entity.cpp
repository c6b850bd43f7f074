// The RobotDynamics entity against the math it wraps, and its laziness: only what is
// read is computed, and a signal recomputes only when the inputs it declares change.
#include "../dynamics/robot_dynamics_graph.hpp"

#include "dynamics/math/centroidal.hpp"
#include "dynamics/math/crba.hpp"
#include "dynamics/math/data.hpp"
#include "dynamics/math/rnea.hpp"
#include "dynamics/math/urdf.hpp"

#include <gtest/gtest.h>

#include <random>

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using sotvsa::Value;

const std::string& kUrdf = sotvsa::dynamics::test::kHrp2Urdf;

struct Robot : sotvsa::dynamics::test::RobotDynamicsGraph {
  Robot() : RobotDynamicsGraph(kUrdf) {}
  std::uint64_t serial(const std::string& s) { return static_cast<sotvsa::OutputBase&>(g.signal("robot." + s)).serial(); }
};

VectorXd some_configuration(const sotvsa::dynamics::Model& m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  VectorXd q(m.nq);
  for (int i = 0; i < m.nq; ++i) q[i] = u(rng);
  q.segment<4>(3).normalize();  // free-flyer quaternion
  return q;
}

TEST(RobotDynamicsEntity, OutputsEqualTheMathLayer) {
  Robot r;
  const auto model = sotvsa::dynamics::load_urdf(kUrdf);
  sotvsa::dynamics::Data data(model);
  const VectorXd q = some_configuration(model, 1);
  const VectorXd v = VectorXd::LinSpaced(model.nv, -1, 1);
  const VectorXd a = VectorXd::LinSpaced(model.nv, 2, -2);
  r.g.set_constant(r.g.signal("robot.q"), Value(q));
  r.g.set_constant(r.g.signal("robot.v"), Value(v));
  r.g.set_constant(r.g.signal("robot.dv"), Value(a));
  const MatrixXd M = sotvsa::dynamics::crba(model, data, q);
  const VectorXd tau = sotvsa::dynamics::rnea(model, data, q, v, a);
  EXPECT_LT((r.read<MatrixXd>("M", 0) - M).norm(), 1e-12);
  EXPECT_LT((r.read<VectorXd>("tau", 0) - tau).norm(), 1e-9);
  // centroidal momentum: the math layer's hg (its own pass with this v)
  sotvsa::dynamics::centroidal_momentum_matrix(model, data, q, v);
  VectorXd hg(6);
  hg << data.hg.lin, data.hg.ang;
  EXPECT_LT((r.read<VectorXd>("hg", 0) - hg).norm(), 1e-9 * (1 + hg.norm()));
  EXPECT_LT((r.read<MatrixXd>("Ag", 0) - data.Ag).norm(), 1e-9 * (1 + data.Ag.norm()));
  // and the identity RNEA = M a + b holds through the signals
  EXPECT_LT((r.read<MatrixXd>("M", 0) * a + r.read<VectorXd>("b", 0) - r.read<VectorXd>("tau", 0)).norm(), 1e-9);
}

TEST(RobotDynamicsEntity, AVelocityChangeDoesNotRecomputeTheInertiaMatrix) {
  Robot r;
  r.read<MatrixXd>("M", 0);
  r.read<VectorXd>("b", 0);
  r.read<VectorXd>("hg", 0);
  const auto m0 = r.serial("M"), b0 = r.serial("b"), ag0 = r.serial("Ag");
  r.g.set_constant(r.g.signal("robot.v"), Value(VectorXd(VectorXd::Ones(36))));
  r.read<MatrixXd>("M", 1);
  r.read<VectorXd>("b", 1);
  r.read<VectorXd>("hg", 1);
  EXPECT_EQ(r.serial("M"), m0) << "M depends on q only";
  EXPECT_EQ(r.serial("Ag"), ag0) << "Ag depends on q only; hg = Ag v reuses it";
  EXPECT_NE(r.serial("b"), b0) << "b depends on v";
}

TEST(RobotDynamicsEntity, FrameSignalsShareOneKinematicsPassPerConfiguration) {
  Robot r;
  r.e->call("add_frame", {Value(std::string("r_sole"))});
  r.e->call("add_frame", {Value(std::string("l_sole"))});
  r.read<MatrixXd>("r_sole_J", 0);
  r.read<MatrixXd>("l_sole_J", 0);
  r.read<MatrixXd>("r_sole_placement", 0);
  EXPECT_EQ(r.read<std::int64_t>("kinematics", 0), 1) << "one pass for three frame signals";
  const MatrixXd P = r.read<MatrixXd>("r_sole_placement", 0);
  const MatrixXd Pl = r.read<MatrixXd>("l_sole_placement", 0);
  EXPECT_NEAR(P(1, 3), -Pl(1, 3), 1e-12) << "the feet are symmetric in the neutral posture";
  EXPECT_LT(P(2, 3), -0.5) << "the sole is below the waist";
}

TEST(RobotDynamicsEntity, ABadUrdfIsRefusedAndTheModelKept) {
  Robot r;
  try {
    r.e->set_parameter("urdf", Value(std::string("/nonexistent/robot.urdf")));
    FAIL();
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos) << e.what();
  }
  EXPECT_EQ(std::get<std::string>(r.e->get_parameter("urdf")), kUrdf);
  EXPECT_EQ(r.read<MatrixXd>("M", 0).rows(), 36);
}

TEST(RobotDynamicsEntity, AnUnknownFrameNamesTheCommandToListThem) {
  Robot r;
  try {
    r.e->call("add_frame", {Value(std::string("r_foot_typo"))});
    FAIL();
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no frame 'r_foot_typo'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("robot:frames()"), std::string::npos) << e.what();
  }
}

}  // namespace
