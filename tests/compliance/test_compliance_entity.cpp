// The ComplianceSolver entity in a graph: its outputs equal the math layer's on the
// planar leg of compliance.md sec. 8 (case (c)), K = 1/Gamma reaches another entity
// through a plug, a vech reference equals the matrix one, and size mismatches and an
// under-constrained support are reported with the signal's name.
#include "compliance_references.hpp"

#include "compliance/math/compliance_solver.hpp"

#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

namespace {

using namespace compliance_test;
using sotvsa::Value;

struct Leg {
  sotvsa::Graph g;
  sotvsa::Entity* e = nullptr;
  VectorXd q = PlanarLeg::posture();
  MatrixXd J = PlanarLeg::task_jacobian(q), JS = PlanarLeg::support_jacobian(q), Jz = J.row(1);
  MatrixXd gamma_star = Eigen::Vector3d(0, 1.0 / 2000, 1.0 / 40000).asDiagonal();
  MatrixXd gamma_zz = MatrixXd::Constant(1, 1, 5e-4);
  Leg() {
    sotvsa::PluginLoader::instance().load("compliance");
    e = &g.create("ComplianceSolver", "compliance");
    e->set_parameter("na", Value(std::int64_t{3}));
    e->set_parameter("nv", Value(std::int64_t{6}));
    e->set_parameter("ns", Value(std::int64_t{3}));
    e->set_parameter("K_min", Value(10.0));   // Gamma <= 1e-1
    e->set_parameter("K_max", Value(1e5));    // Gamma >= 1e-5
    e->set_parameter("Gamma_ref", Value(1e-3));
    e->call("add_task", {Value(std::string("z")), Value(std::int64_t{1})});
    e->call("add_task", {Value(std::string("trunk")), Value(std::int64_t{3})});
    set("support_J", JS);
    set("z_J", Jz);
    set("z_gamma_ref", gamma_zz);
    set("trunk_J", J);
    set("trunk_gamma_ref", gamma_star);
  }
  void set(const std::string& s, const MatrixXd& m) { g.set_constant(g.signal("compliance." + s), Value(m)); }
  template <class T>
  T read(const std::string& s, sotvsa::Tick t) {
    return std::get<T>(g.signal("compliance." + s).value_at(t));
  }
};

TEST(ComplianceSolverEntity, OutputsEqualTheMathLayer) {
  Leg leg;
  using namespace sotvsa::compliance;
  ComplianceSolver math(6, 3, 3, {TaskVech(1), TaskVech(3)});
  math.set_bounds(VectorXd::Constant(3, 1e-5), VectorXd::Constant(3, 1e-1));
  math.set_reference(VectorXd::Constant(3, 1e-3));
  ASSERT_EQ(math.solve(leg.JS, {&leg.Jz, &leg.J}, {&leg.gamma_zz, &leg.gamma_star}), ComplianceStatus::ok);
  const VectorXd Gamma = leg.read<VectorXd>("Gamma", 0);
  EXPECT_LT((Gamma - math.compliance()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(Gamma[1], 2.0607e-2, 0.00005e-2) << "the worked example's soft knee";
  EXPECT_LT((leg.read<VectorXd>("K", 0) - Gamma.cwiseInverse()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((leg.read<MatrixXd>("trunk_gamma", 0) - math.achieved(1)).norm(), 1e-15);
  EXPECT_NEAR(leg.read<MatrixXd>("z_gamma", 0)(0, 0), 5e-4, 1e-13);
  EXPECT_FALSE(leg.read<bool>("fault", 0));
  // "ok", then the trunk's missed axes (MissedAxesAreOutputsAndInTheDiagnosis)
  const std::string diagnosis = std::get<std::string>(*leg.e->call("diagnosis", {}));
  EXPECT_EQ(diagnosis.substr(0, diagnosis.find(';')), "ok") << diagnosis;
  for (int a = 0; a < 3; ++a)
    EXPECT_EQ(leg.read<VectorXd>("trunk_error", 0)[a], math.misses().error(1)[a]) << "axis " << a;
}

// The worked example's trunk reference asks the rotation 1/40000 with the knee soft for
// the z level: out of reach. The per-axis errors are the KKT statics' (an independent
// reference) minus the reference, `misses` counts the axes off by more than
// miss_tolerance, and diagnosis() names them with the joints at their bounds.
TEST(ComplianceSolverEntity, MissedAxesAreOutputsAndInTheDiagnosis) {
  Leg leg;
  using namespace sotvsa::compliance;
  const VectorXd Gamma = leg.read<VectorXd>("Gamma", 0);
  const MatrixXd statics = kkt_task_compliance(leg.J, leg.JS, Gamma);
  const VectorXd error = leg.read<VectorXd>("trunk_error", 0), relative = leg.read<VectorXd>("trunk_relative_error", 0);
  ASSERT_EQ(error.size(), 3);
  std::int64_t expected_misses = 0;
  for (int a = 0; a < 3; ++a) {
    const double asked = leg.gamma_star(a, a);
    EXPECT_NEAR(error[a], statics(a, a) - asked, 1e-12 * statics.norm()) << "axis " << a;
    if (asked > 0) {
      EXPECT_NEAR(relative[a], (statics(a, a) - asked) / asked, 1e-9) << "axis " << a;
      if (std::abs(statics(a, a) - asked) > 0.1 * asked) ++expected_misses;
    } else {
      EXPECT_TRUE(std::isinf(relative[a])) << "axis " << a << ": a 0 reference has no relative error";
    }
  }
  EXPECT_NEAR(leg.read<VectorXd>("z_error", 0)[0], 0.0, 1e-13) << "level 1 is met";
  const std::int64_t misses = leg.read<std::int64_t>("misses", 0);
  EXPECT_GE(misses, expected_misses);
  const std::string diagnosis = std::get<std::string>(*leg.e->call("diagnosis", {}));
  std::printf("[measured] entity diagnosis: %s\n", diagnosis.c_str());
  EXPECT_EQ(diagnosis.rfind("ok; ", 0), 0u) << diagnosis;
  EXPECT_NE(diagnosis.find(std::to_string(misses) + " task axes missed"), std::string::npos) << diagnosis;
  EXPECT_NE(diagnosis.find("trunk.2: achieved"), std::string::npos) << diagnosis;
  // the soft knee of level 1 (Gamma 2.06e-2, the worked example) is what makes the trunk soft
  EXPECT_NE(diagnosis.find("most of it from joint 1 ("), std::string::npos) << diagnosis;
  // a looser tolerance: fewer misses (the parameter reaches the math layer)
  leg.e->set_parameter("miss_tolerance", Value(1e9));
  EXPECT_EQ(leg.read<std::int64_t>("misses", 1), 0);
  EXPECT_EQ(std::get<std::string>(*leg.e->call("diagnosis", {})), "ok");
}

// With actuators, K stays where each spring holds it inside its MPC's barrier (AwAS:
// 2 k r^2, k = 1e5 N/m, r in [0.02, 0.10] less 5 % of the range at each end), and a torque
// on tau_ref raises K to the model's exact bound (|tau| - c) / s at its deflection limit
// (MACCEPA's free zone d = 0.6 - 0.06 rad; c, s the closed forms of docs/compliance.md
// sec. 12 with k = 2e4 N/m, B = 0.08, C = 0.25 m), above the linear |tau| / d at 200 N m.
TEST(ComplianceSolverEntity, ActuatorsAndTorquesBoundTheStiffness) {
  Leg leg;
  leg.e->set_parameter("actuators", Value(std::string("AwAS MACCEPA AwAS")));
  const VectorXd K = leg.read<VectorXd>("K", 0);
  const double awas_min = 2e5 * 0.024 * 0.024, awas_max = 2e5 * 0.096 * 0.096;
  for (int j : {0, 2}) {
    EXPECT_GE(K[j], awas_min * (1 - 1e-12)) << "joint " << j;
    EXPECT_LE(K[j], awas_max * (1 + 1e-12)) << "joint " << j;
  }
  EXPECT_LT(K[1], 471.0) << "MACCEPA's mechanical top";
  leg.set("tau_ref", Eigen::Vector3d(0.0, 200.0, 0.0));
  const VectorXd K2 = leg.read<VectorXd>("K", 1);
  const double d = 0.54, L = std::sqrt(0.08 * 0.08 + 0.25 * 0.25 - 2 * 0.08 * 0.25 * std::cos(d));
  const double c = 2e4 * 0.08 * 0.25 * std::sin(d) * (1 - 0.17 / L), s = 0.17 * std::sin(d) / L;
  EXPECT_NEAR(K2[1], (200.0 - c) / s, 1e-9 * K2[1]) << "the knee carries 200 N m at exactly 0.54 rad";
  EXPECT_GT(K2[1], 200.0 / d) << "the linear bound is too soft at 200 N m";
  try {
    leg.e->set_parameter("actuators", Value(std::string("AwAS")));
    ADD_FAILURE() << "one model for three joints was accepted";
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("actuators gives 1 models, the solver has na = 3"), std::string::npos) << e.what();
  }
}

TEST(ComplianceSolverEntity, StiffnessFeedsAnotherEntityThroughAPlug) {
  Leg leg;
  sotvsa::PluginLoader::instance().load("std");
  auto& gain = leg.g.create("Gain", "half");
  gain.set_parameter("k", Value(0.5));
  leg.g.plug("compliance.K", "half.u");
  const VectorXd K = leg.read<VectorXd>("K", 0);
  const VectorXd half = std::get<VectorXd>(leg.g.signal("half.out").value_at(0));
  EXPECT_LT((half - 0.5 * K).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(K[1], 1 / 2.0607e-2, 0.01);
}

TEST(ComplianceSolverEntity, AVechReferenceEqualsTheMatrix) {
  Leg leg;
  const VectorXd first = leg.read<VectorXd>("Gamma", 0);
  // the upper triangle column by column: (0,0), (0,1), (1,1), (0,2), (1,2), (2,2)
  VectorXd vech(6);
  vech << 0, 0, 1.0 / 2000, 0, 0, 1.0 / 40000;
  leg.g.set_constant(leg.g.signal("compliance.trunk_gamma_ref"), Value(vech));
  EXPECT_LT((leg.read<VectorXd>("Gamma", 1) - first).cwiseAbs().maxCoeff(), 1e-18);
}

// An infinite damping or length scale is refused, naming the parameter and the value.
TEST(ComplianceSolverEntity, InfiniteTuningIsRefused) {
  Leg leg;
  for (const char* p : {"damping", "length_scale"}) {
    try {
      leg.e->set_parameter(p, Value(std::numeric_limits<double>::infinity()));
      ADD_FAILURE() << p << " = inf was accepted";
    } catch (const sotvsa::Error& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("cannot set compliance.") + p + " to inf"), std::string::npos)
          << e.what();
    }
  }
}

TEST(ComplianceSolverEntity, SizeMismatchesNameTheSignalAndTheSizes) {
  Leg leg;
  try {
    leg.set("trunk_J", MatrixXd::Zero(2, 6));
    FAIL();
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("compliance.trunk_J"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("3x6"), std::string::npos) << e.what();
  }
  leg.set("trunk_gamma_ref", MatrixXd::Zero(2, 2));
  try {
    leg.read<VectorXd>("Gamma", 0);
    FAIL();
  } catch (const sotvsa::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("compliance.trunk_gamma_ref is 2x2, it must be 3x3 or its vech (6x1)"), std::string::npos) << what;
  }
  try {
    leg.e->set_parameter("K_min", Value(VectorXd(VectorXd::Ones(2))));
    FAIL();
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("K_min has 2 entries, give 1 or na = 3"), std::string::npos) << e.what();
  }
  try {
    leg.e->set_parameter("na", Value(std::int64_t{4}));
    FAIL();
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("sizes are fixed once tasks exist"), std::string::npos) << e.what();
  }
}

TEST(ComplianceSolverEntity, AnUnderConstrainedSupportRaisesFaultAndHoldsGamma) {
  Leg leg;
  const VectorXd good = leg.read<VectorXd>("Gamma", 0);
  MatrixXd line = leg.JS;
  line.row(2).setZero();  // the sole may rotate: the locked leg can still move
  leg.set("support_J", line);
  EXPECT_TRUE(leg.read<bool>("fault", 1));
  EXPECT_EQ(leg.read<VectorXd>("Gamma", 1), good);
  EXPECT_NE(std::get<std::string>(*leg.e->call("diagnosis", {})).find("under-constrained"), std::string::npos);
}

}  // namespace

// Unbounded, case (c) of the worked example gives Gamma = (-0.0122, 0.0206, -0.0089):
// the negative compliances are no stiffness, so K is NaN there (the MPC's free mode,
// never a negative target), the knee's K is 1/Gamma, and fault and diagnosis() say so.
TEST(ComplianceSolverEntity, ANonPositiveComplianceGivesNoStiffnessAndRaisesFault) {
  Leg leg;
  leg.e->set_parameter("bounded", Value(false));
  const VectorXd Gamma = leg.read<VectorXd>("Gamma", 0);
  ASSERT_LT(Gamma[0], 0.0);
  ASSERT_GT(Gamma[1], 0.0);
  ASSERT_LT(Gamma[2], 0.0);
  const VectorXd K = leg.read<VectorXd>("K", 0);
  EXPECT_TRUE(std::isnan(K[0]));
  EXPECT_TRUE(std::isnan(K[2]));
  EXPECT_NEAR(K[1], 1.0 / Gamma[1], 1e-12 * K[1]);
  EXPECT_TRUE(leg.read<bool>("fault", 0));
  const std::string diagnosis = std::get<std::string>(*leg.e->call("diagnosis", {}));
  EXPECT_NE(diagnosis.find("joint 0 (0-based) has Gamma <= 0"), std::string::npos) << diagnosis;
}

// Double support on a random system whose references are not reachable together. The
// Levenberg-Marquardt alone stopped at its iteration cap here; the Newton step that now
// follows it ends at a first-order point of the bounded problem (its stopping rule), so
// the solve converges, and diagnosis() must say what the math layer says: no cap
// reached, no fault. (No known case reaches the Newton solve's guard cap of 50, so the
// capped branch of the diagnosis is not exercised by a test.)
TEST(ComplianceSolverEntity, TheDiagnosisSaysWhetherDoubleSupportReachedItsCap) {
  using namespace sotvsa::compliance;
  constexpr int na = 30, nv = 36, ns = 12;
  std::mt19937 rng(51);
  const MatrixXd JS = random_matrix(ns, nv, rng);
  // Three 3-D tasks (3-D: the entity applies no 6-D scaling, so the math below is the
  // same problem), random PSD references: together not reachable.
  std::vector<MatrixXd> J, target;
  for (int k = 0; k < 3; ++k) {
    J.push_back(random_matrix(3, nv, rng));
    target.push_back(random_psd(3, rng, 0.05));
  }
  sotvsa::PluginLoader::instance().load("compliance");
  sotvsa::Graph g;
  sotvsa::Entity& e = g.create("ComplianceSolver", "c");
  e.set_parameter("na", Value(std::int64_t{na}));
  e.set_parameter("ns", Value(std::int64_t{ns}));
  e.set_parameter("K_min", Value(10.0));
  e.set_parameter("K_max", Value(1e4));
  g.set_constant(g.signal("c.support_J"), Value(JS));
  for (int k = 0; k < 3; ++k) {
    const std::string name = "t" + std::to_string(k);
    e.call("add_task", {Value(name), Value(std::int64_t{3})});
    g.set_constant(g.signal("c." + name + "_J"), Value(J[k]));
    g.set_constant(g.signal("c." + name + "_gamma_ref"), Value(target[k]));
  }
  std::get<VectorXd>(g.signal("c.Gamma").value_at(0));
  ComplianceSolver math(nv, na, ns, {TaskVech(3), TaskVech(3), TaskVech(3)});
  math.set_bounds(VectorXd::Constant(na, 1e-4), VectorXd::Constant(na, 1e-1));
  math.solve(JS, {&J[0], &J[1], &J[2]}, {&target[0], &target[1], &target[2]});
  const std::string diagnosis = std::get<std::string>(*e.call("diagnosis", {}));
  const bool says_cap = diagnosis.find("stopped at its iteration cap") != std::string::npos;
  EXPECT_TRUE(math.hyperstatic_converged()) << "the Newton step should end this unreachable case at its best point";
  EXPECT_EQ(says_cap, !math.hyperstatic_converged()) << diagnosis;
  EXPECT_FALSE(std::get<bool>(g.signal("c.fault").value_at(0))) << "a best iterate is no fault";
}
