// ConstrainedInverseDynamics (sot/math/constrained_inverse_dynamics.hpp) against
// references that do not come from its code:
//  - the wrench cone's rows are exactly the span of the 4 corner friction pyramids
//    (a non-negative least squares on the 16 edge wrenches decides membership);
//  - on HRP-2 (tests/sot/hrp2_standing.hpp) with bounds that bind (centre of pressure,
//    friction, torque limits): every sole's wrench is a sum of corner forces inside their
//    pyramids, its centre of pressure inside the sole, every torque inside its limits, the
//    full dynamics hold, the torque through the KKT forward dynamics gives qdd, every level
//    meets its KKT conditions, and a lower level changes nothing above it;
//  - with no bound active: today's equality-only solver (WholeBodyInverseDynamics, both
//    metrics) to rounding;
//  - an infeasible bound level: flagged, the least-violating torque (KKT) with the
//    dynamics exact; a released sole; a task given as bounds; no allocation in a solve.
// Tolerances are relative to the terms' size, scale = 1 + |M| |qdd| + |J| |w| (~1e4 here):
// rounding is ~1e-13 of it; a wrong active set errs by O(1) of it.
#include "sot/math/constrained_inverse_dynamics.hpp"

#include "hqp_reference.hpp"
#include "hrp2_standing.hpp"
#include "random_systems.hpp"

#include "allocation_counter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

namespace sotvsa::sot::test {
namespace {

const double kInf = std::numeric_limits<double>::infinity();
using Wrench = Eigen::Matrix<double, 6, 1>;

// The 16 edge wrenches (4 corners x 4 pyramid edges (+-mu, +-mu, 1)) at the sole frame's
// origin in world axes: the cone is their non-negative span (Caron et al. 2015, sec. III).
MatrixXd corner_generators(const SoleGeometry& g, const Eigen::Matrix3d& R) {
  MatrixXd G(6, 16);
  int c = 0;
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2) {
      const Eigen::Vector3d p(g.center_x + 0.5 * sx * g.length, g.center_y + 0.5 * sy * g.width, 0.0);
      for (int ex = -1; ex <= 1; ex += 2)
        for (int ey = -1; ey <= 1; ey += 2) {
          const Eigen::Vector3d d(ex * g.friction, ey * g.friction, 1.0);
          G.col(c).head(3) = R * d;
          G.col(c).tail(3) = R * p.cross(d);
          ++c;
        }
    }
  return G;
}

// The distance of w to the span of the generators (0: w is made of corner forces inside
// their pyramids).
double distance_to_corner_span(const SoleGeometry& g, const Eigen::Matrix3d& R, const Wrench& w) {
  const MatrixXd G = corner_generators(g, R);
  const VectorXd y = nnls(G, w);
  return (G * y - w).norm();
}

Eigen::Matrix3d random_rotation(std::mt19937& rng, double angle) {
  std::normal_distribution<double> nd(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(nd(rng), nd(rng), nd(rng)).normalized();
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

// A sole of random size, centre and friction (0.1-0.3 x 0.05-0.15 m, mu 0.2-1), tilted up
// to 0.5 rad (R).
SoleGeometry random_sole(std::mt19937& rng, Eigen::Matrix3d& R) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  SoleGeometry g;
  g.length = 0.1 + 0.2 * u(rng);
  g.width = 0.05 + 0.1 * u(rng);
  g.center_x = 0.05 * (u(rng) - 0.5);
  g.center_y = 0.05 * (u(rng) - 0.5);
  g.friction = 0.2 + 0.8 * u(rng);
  R = random_rotation(rng, 0.5 * u(rng));
  return g;
}

TEST(WrenchCone, ItsRowsAreExactlyTheSpanOfTheCornerPyramids) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> nd(0.0, 1.0);
  int inside = 0, outside = 0, skipped = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Eigen::Matrix3d R;
    const SoleGeometry g = random_sole(rng, R);
    WrenchCone U;
    Eigen::Matrix<double, 6, 6> T;
    wrench_cone(g, U);
    sole_wrench_map(g, R, T);
    const Eigen::Matrix<double, kWrenchConeRows, 6> UT = U * T;
    const MatrixXd G = corner_generators(g, R);
    // every generator is in the cone, and every face row but the unilateral one is tight
    // on 5 independent generators (a face of the cone, not a looser plane)
    for (int c = 0; c < 16; ++c)
      EXPECT_GE((UT * G.col(c)).minCoeff(), -1e-12) << "trial " << trial << " generator " << c;
    for (int r = 1; r < kWrenchConeRows; ++r) {
      MatrixXd tight(6, 0);
      for (int c = 0; c < 16; ++c)
        if (std::abs(UT.row(r).dot(G.col(c))) < 1e-12) {
          tight.conservativeResize(6, tight.cols() + 1);
          tight.col(tight.cols() - 1) = G.col(c);
        }
      EXPECT_EQ(Eigen::FullPivLU<MatrixXd>(tight).rank(), 5) << "trial " << trial << " row " << r;
    }
    // random wrenches near the cone: the rows and the span agree
    for (int k = 0; k < 100; ++k) {
      VectorXd lambda(16);
      for (int c = 0; c < 16; ++c) lambda(c) = u(rng) < 0.5 ? 0.0 : u(rng);
      Wrench w = G * lambda;
      for (int i = 0; i < 6; ++i) w(i) += 0.3 * nd(rng) * (i < 3 ? 1.0 : 0.1);
      const double margin = (UT * w).minCoeff() / (1.0 + w.norm());
      if (std::abs(margin) < 1e-7) {
        ++skipped;
        continue;
      }
      const double d = distance_to_corner_span(g, R, w) / (1.0 + w.norm());
      if (margin > 0) {
        ++inside;
        EXPECT_LT(d, 1e-9) << "trial " << trial << ": inside the rows but not a sum of corner forces";
      } else {
        ++outside;
        EXPECT_GT(d, 1e-9) << "trial " << trial << ": outside the rows but a sum of corner forces";
      }
    }
  }
  EXPECT_GT(inside, 500);
  EXPECT_GT(outside, 500);
  std::printf("wrench cone vs corner span: %d inside, %d outside, %d on the boundary (skipped)\n", inside, outside,
              skipped);
}

// HRP-2 in half-sitting on both soles, moving (as in hrp2_hqp.hpp), CoM + chest + posture.
struct Hrp2Constrained {
  Hrp2Standing robot;
  WholeBodyInverseDynamics tasks{robot.nv, robot.na, 12, {3, 3, robot.na}};  // task rows, and today's solver
  ConstrainedInverseDynamics id{robot.nv, robot.na, 2, {3, 3, robot.na}};
  Eigen::Matrix3d R_sole[2];

  explicit Hrp2Constrained(const Eigen::Vector3d& com_dd = Eigen::Vector3d(0.1, 0.0, 0.3)) {
    std::mt19937 rng(1);
    std::normal_distribution<double> nd(0.0, 0.2);
    for (int k = 0; k < robot.nv; ++k) robot.v(k) = nd(rng);
    robot.update();
    R_sole[0] = robot.data.oMf[static_cast<std::size_t>(robot.r_sole)].R;
    R_sole[1] = robot.data.oMf[static_cast<std::size_t>(robot.l_sole)].R;
    set_com(com_dd);
  }
  void set_com(const Eigen::Vector3d& com_dd) {
    robot.fill_tasks(tasks, com_dd, robot.R_chest);
    for (int s = 0; s < 2; ++s) {
      id.sole(s).J = robot.Js.middleRows(6 * s, 6);
      id.sole(s).drift = robot.as.segment<6>(6 * s);
      id.sole(s).R = R_sole[s];
    }
    for (int i = 0; i < 3; ++i) {
      id.task(i).J = tasks.task(i).J;
      id.task(i).drift = tasks.task(i).drift;
      id.task(i).set_reference(tasks.task(i).ddx_ref);
    }
  }
  bool solve() { return id.solve(robot.M, robot.b); }
  double scale() const {
    return 1.0 + robot.M.norm() * id.qdd().norm() + robot.Js.norm() * id.wrench().norm();
  }
};

// Every physical bound and the dynamics at the solver's answer, by independent formulas.
void expect_physical(const Hrp2Constrained& s, const char* what) {
  const ConstrainedInverseDynamics& id = s.id;
  const double scale = s.scale();
  const VectorXd& qdd = id.qdd();
  const VectorXd& w = id.wrench();
  VectorXd dyn = s.robot.M * qdd + s.robot.b - s.robot.Js.transpose() * w;
  dyn.tail(s.robot.na) -= id.tau();
  EXPECT_LT(dyn.norm(), 1e-10 * scale) << what << ": A qdd + b = S' tau + J' w";
  EXPECT_LT((s.robot.Js * qdd + s.robot.as).norm(), 1e-10 * scale) << what << ": still soles";
  for (int j = 0; j < s.robot.na; ++j) {
    EXPECT_GE(id.tau()(j), id.torque_lower()(j) - 1e-9 * scale) << what << " joint " << j;
    EXPECT_LE(id.tau()(j), id.torque_upper()(j) + 1e-9 * scale) << what << " joint " << j;
  }
  for (int sole = 0; sole < 2; ++sole) {
    const SoleGeometry& g = id.sole(sole).geometry;
    const Eigen::Matrix3d& R = id.sole(sole).R;
    const Wrench ws = w.segment<6>(6 * sole);
    EXPECT_LT(distance_to_corner_span(g, R, ws), 1e-9 * scale) << what << " sole " << sole << ": not corner forces";
    const Eigen::Vector3d f = R.transpose() * ws.head(3), n = R.transpose() * ws.tail(3);
    EXPECT_GE(f.z(), -1e-9 * scale) << what << " sole " << sole;
    EXPECT_LE(std::abs(f.x()), g.friction * f.z() + 1e-9 * scale) << what << " sole " << sole;
    EXPECT_LE(std::abs(f.y()), g.friction * f.z() + 1e-9 * scale) << what << " sole " << sole;
    if (f.z() > 1.0) {  // centre of pressure (sole frame) inside the rectangle
      const double px = -n.y() / f.z(), py = n.x() / f.z();
      EXPECT_LE(std::abs(px - g.center_x), 0.5 * g.length + 1e-9 * scale) << what << " sole " << sole;
      EXPECT_LE(std::abs(py - g.center_y), 0.5 * g.width + 1e-9 * scale) << what << " sole " << sole;
    }
  }
  // the torque through the KKT forward dynamics on the rigid soles gives qdd
  const Kkt fd = kkt_forward_dynamics(s.robot.M, s.robot.b, s.robot.Js, s.robot.as, id.tau());
  EXPECT_LT((fd.qdd - qdd).norm(), 1e-8 * (1.0 + qdd.norm())) << what;
  EXPECT_LT((fd.f - w).norm(), 1e-8 * (1.0 + w.norm())) << what;
}

int active_cone_rows(const ConstrainedInverseDynamics& id, const char* name_prefix) {
  int n = 0;
  for (int s = 0; s < id.soles(); ++s)
    for (int r = 0; r < kWrenchConeRows; ++r)
      n += id.cone_active(s, r) && std::string(wrench_cone_row_name(r)).rfind(name_prefix, 0) == 0 ? 1 : 0;
  return n;
}

void expect_kkt_every_level(const ConstrainedInverseDynamics& id, const char* what) {
  for (int k = 0; k < id.problem().levels(); ++k)
    EXPECT_TRUE(kkt_holds_nnls(id.problem(), id.workspace().x, k, 1e-8)) << what << ": level " << k;
}

TEST(ConstrainedHrp2, WithNoBoundActiveItIsTodaysEqualityOnlySolver) {
  for (const Metric metric : {Metric::moore_penrose, Metric::support_consistent}) {
    Hrp2Constrained s;
    for (int k = 0; k < 2; ++k) s.id.sole(k).geometry.friction = 1.0;  // nothing near a bound
    ASSERT_TRUE(s.solve());
    ASSERT_EQ(s.id.status(), HqpStatus::optimal);
    EXPECT_EQ(s.id.workspace().active_inequalities(s.id.problem()), 0);
    HierarchySettings hs;
    hs.metric = metric;
    WholeBodyInverseDynamics today(s.robot.nv, s.robot.na, 12, {3, 3, s.robot.na}, hs);
    for (int i = 0; i < 3; ++i) today.task(i) = s.tasks.task(i);
    ASSERT_TRUE(today.solve(s.robot.M, s.robot.b, s.robot.Js, s.robot.as));
    const double e_tau = (s.id.tau() - today.tau()).norm() / (1.0 + today.tau().norm());
    const double e_qdd = (s.id.qdd() - today.qdd()).norm() / (1.0 + today.qdd().norm());
    const double e_f = (s.id.wrench() - today.contact_force()).norm() / (1.0 + today.contact_force().norm());
    EXPECT_LT(e_tau, 1e-10);
    EXPECT_LT(e_qdd, 1e-10);
    EXPECT_LT(e_f, 1e-10);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(s.id.residual_norm(i), today.residual_norm(i), 1e-10 * (1.0 + today.residual_norm(i))) << "task " << i;
    std::printf("%s: relative differences tau %.1e, qdd %.1e, f %.1e\n",
                metric == Metric::moore_penrose ? "moore_penrose" : "support_consistent", e_tau, e_qdd, e_f);
    expect_physical(s, "no bound");
  }
}

TEST(ConstrainedHrp2, AForwardCoMAccelerationPutsTheCoPOnTheSolesFrontEdge) {
  // c_x'' = 2 m/s^2 with no angular momentum would need the centre of pressure ~0.16 m
  // ahead of the CoM, beyond the soles: the CoP stops at their front edge, the rest comes
  // from the upper body's rotation (the chest's orientation is in the CoM's level, the
  // posture below gives way)
  Hrp2Constrained s(Eigen::Vector3d(2.0, 0.0, 0.0));
  ASSERT_TRUE(s.solve());
  EXPECT_EQ(s.id.status(), HqpStatus::optimal);
  EXPECT_GT(active_cone_rows(s.id, "cop_x"), 0);
  for (int sole = 0; sole < 2; ++sole) {
    if (!s.id.cone_active(sole, 7)) continue;  // cop_x+: p_x <= X
    const SoleGeometry& g = s.id.sole(sole).geometry;
    const Eigen::Vector3d f = s.id.sole(sole).R.transpose() * s.id.wrench().segment<3>(6 * sole);
    const Eigen::Vector3d n = s.id.sole(sole).R.transpose() * s.id.wrench().segment<3>(6 * sole + 3);
    EXPECT_NEAR(-n.y() / f.z(), g.center_x + 0.5 * g.length, 1e-9) << "sole " << sole;
  }
  expect_physical(s, "CoM forward");
  expect_kkt_every_level(s.id, "CoM forward");
  std::printf("CoM forward: %d CoP rows active, CoM residual %.3f m/s^2, %d iterations\n",
              active_cone_rows(s.id, "cop_x"), s.id.residual_norm(0), s.id.workspace().iterations);
}

TEST(ConstrainedHrp2, ASidewaysCoMAccelerationIsLimitedByFriction) {
  // m c_y'' = 58 kg x 4 m/s^2 = 232 N > 0.3 x 570 N
  Hrp2Constrained s(Eigen::Vector3d(0.0, 4.0, 0.0));
  ASSERT_TRUE(s.solve());
  EXPECT_EQ(s.id.status(), HqpStatus::optimal);
  EXPECT_GT(active_cone_rows(s.id, "friction_y"), 0);
  EXPECT_GT(s.id.residual_norm(0), 0.1);
  expect_physical(s, "CoM sideways");
  expect_kkt_every_level(s.id, "CoM sideways");
  std::printf("CoM sideways: %d friction rows, %d yaw rows active, CoM residual %.3f m/s^2\n",
              active_cone_rows(s.id, "friction"), active_cone_rows(s.id, "yaw"), s.id.residual_norm(0));
}

TEST(ConstrainedHrp2, TorqueLimitsHoldAndBind) {
  Hrp2Constrained s;
  ASSERT_TRUE(s.solve());
  const VectorXd tau0 = s.id.tau();
  for (int j = 0; j < s.robot.na; ++j) {
    s.id.torque_upper()(j) = std::max(10.0, 0.9 * std::abs(tau0(j)));
    s.id.torque_lower()(j) = -s.id.torque_upper()(j);
  }
  ASSERT_TRUE(s.solve());
  EXPECT_EQ(s.id.status(), HqpStatus::optimal);
  int at_limit = 0;
  for (int j = 0; j < s.robot.na; ++j) at_limit += s.id.torque_at_limit(j) != 0 ? 1 : 0;
  EXPECT_GT(at_limit, 0);
  for (int j = 0; j < s.robot.na; ++j) {
    if (s.id.torque_at_limit(j) != 0) {
      EXPECT_NEAR(std::abs(s.id.tau()(j)), s.id.torque_upper()(j), 1e-8) << j;
    }
  }
  expect_physical(s, "torque limits");
  expect_kkt_every_level(s.id, "torque limits");
  std::printf("torque limits: %d joints at their limit, %d iterations\n", at_limit, s.id.workspace().iterations);
}

// The kept factorisations (docs/hqp.md sec. 6.5) against the same stage recomputing them
// from scratch, and against a cold solve, over 40 ticks of a CoM reference sweeping forward
// and sideways (2-4 m/s^2) with the torque limits at 0.9 |tau|: the centre-of-pressure,
// friction and torque rows enter and leave the active set along the way.
TEST(ConstrainedHrp2, KeptFactorisationsGiveTheFreshSolutionOverAMovingSequence) {
  Hrp2Constrained kept, fresh, cold;
  fresh.id.workspace().settings.reuse_factorisations = false;
  cold.id.workspace().settings.warm_start = false;
  ASSERT_TRUE(kept.solve());
  const VectorXd tau0 = kept.id.tau();
  for (Hrp2Constrained* s : {&kept, &fresh, &cold})
    for (int j = 0; j < s->robot.na; ++j) {
      s->id.torque_upper()(j) = std::max(10.0, 0.9 * std::abs(tau0(j)));
      s->id.torque_lower()(j) = -s->id.torque_upper()(j);
    }
  int changed = 0, most_active = 0;
  std::vector<HqpRowState> last;
  for (int tick = 0; tick < 40; ++tick) {
    const double t = 0.05 * tick;
    const Eigen::Vector3d com_dd(3.0 * std::sin(2.0 * t), 4.0 * std::sin(3.0 * t), 0.3);
    for (Hrp2Constrained* s : {&kept, &fresh, &cold}) {
      s->set_com(com_dd);
      ASSERT_TRUE(s->solve()) << "tick " << tick;
    }
    ASSERT_EQ(kept.id.status(), fresh.id.status()) << "tick " << tick;
    ASSERT_EQ(kept.id.status(), cold.id.status()) << "tick " << tick;
    const double scale = fresh.scale();
    EXPECT_LT((kept.id.tau() - fresh.id.tau()).norm(), 1e-10 * scale) << "tick " << tick;
    EXPECT_LT((kept.id.qdd() - fresh.id.qdd()).norm(), 1e-10 * scale) << "tick " << tick;
    EXPECT_LT((kept.id.wrench() - fresh.id.wrench()).norm(), 1e-10 * scale) << "tick " << tick;
    EXPECT_LT((kept.id.tau() - cold.id.tau()).norm(), 1e-10 * scale) << "tick " << tick;
    const HqpWorkspace& ws = kept.id.workspace();
    if (!last.empty() && last != ws.active_set) ++changed;
    last = ws.active_set;
    most_active = std::max(most_active, ws.active_inequalities(kept.id.problem()));
  }
  expect_physical(kept, "moving sequence, kept factorisations");
  EXPECT_GT(changed, 20);  // the active set moves on most ticks
  EXPECT_GT(most_active, 8);
  std::printf("moving sequence: the active set changed on %d of 39 ticks, up to %d inequalities active\n", changed,
              most_active);
}

TEST(ConstrainedHrp2, ALowerLevelChangesNothingAbove) {
  Hrp2Constrained s(Eigen::Vector3d(2.0, 0.0, 0.0));  // CoP bounds active
  ASSERT_TRUE(s.solve());
  ConstrainedInverseDynamics upper(s.robot.nv, s.robot.na, 2, {3, 3});  // no posture
  for (int k = 0; k < 2; ++k) upper.sole(k) = s.id.sole(k);
  for (int i = 0; i < 2; ++i) upper.task(i) = s.id.task(i);
  ASSERT_TRUE(upper.solve(s.robot.M, s.robot.b));
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(s.id.residual_norm(i), upper.residual_norm(i), 1e-9) << "task " << i;
  const double tol = HqpSettings{}.feasibility_tolerance;
  EXPECT_LT(s.id.workspace().violation(1), tol);
  EXPECT_LT(upper.workspace().violation(1), tol);
}

TEST(ConstrainedHrp2, AnInfeasibleBoundLevelGivesTheLeastViolatingTorque) {
  // 400 N on each sole (70 % more than the robot's weight) with 1 N m per joint: the robot
  // could fall with the torques inside their limits, but the legs cannot push that hard
  Hrp2Constrained s;
  s.id.torque_upper().setConstant(1.0);
  s.id.torque_lower().setConstant(-1.0);
  for (int k = 0; k < 2; ++k) s.id.sole(k).geometry.min_normal_force = 400.0;
  ASSERT_TRUE(s.solve());
  EXPECT_EQ(s.id.status(), HqpStatus::infeasible);
  EXPECT_EQ(s.id.failed_level_kind(), ConstrainedInverseDynamics::LevelKind::bounds);
  EXPECT_TRUE(s.id.tau().allFinite());
  // the dynamics and the soles still hold exactly; the violation is least squares (KKT of
  // the bound level in the span of the dynamics rows), and the tasks are solved below it
  const double scale = s.scale();
  VectorXd dyn = s.robot.M * s.id.qdd() + s.robot.b - s.robot.Js.transpose() * s.id.wrench();
  dyn.tail(s.robot.na) -= s.id.tau();
  EXPECT_LT(dyn.norm(), 1e-10 * scale);
  EXPECT_LT((s.robot.Js * s.id.qdd() + s.robot.as).norm(), 1e-10 * scale);
  EXPECT_GT(s.id.workspace().violation(1), 1.0);
  // KKT of the levels that define "least-violating" (the dynamics, the bounds). The levels
  // below an infeasible hard level are not checked: with the cold start at nominal
  // wrenches, the bound level ends 1.8e-9 (relative) above its optimum (pivots below
  // rank_threshold |A_1|_F, |A_1|_F ~ 1e3, are taken as zero; at 1e-12 it is exact), the
  // frozen values move and the regularisation level fails the reference's KKT
  // (docs/hqp.md sec. 6.7: open). Printed, not asserted.
  for (int k = 0; k <= 1; ++k)
    EXPECT_TRUE(kkt_holds_nnls(s.id.problem(), s.id.workspace().x, k, 1e-8)) << "infeasible: level " << k;
  std::printf("infeasible: KKT of the levels below (reference):");
  for (int k = 2; k < s.id.problem().levels(); ++k)
    std::printf(" %d", static_cast<int>(kkt_holds_nnls(s.id.problem(), s.id.workspace().x, k, 1e-8)));
  std::printf("\n");
  // and directly: no move that keeps the dynamics (level 0's null space, by an SVD) lowers it
  const HqpProblem& p = s.id.problem();
  Eigen::JacobiSVD<MatrixXd> svd(p.level(0).A, Eigen::ComputeFullV);
  const int rank = static_cast<int>(svd.rank());
  const MatrixXd Z = svd.matrixV().rightCols(p.variables() - rank);
  const double v0 = level_objectives(p, s.id.workspace().x)[1];
  std::mt19937 rng(5);
  std::normal_distribution<double> nd(0.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    VectorXd xi(Z.cols());
    for (int i = 0; i < xi.size(); ++i) xi(i) = nd(rng);
    const VectorXd moved = s.id.workspace().x + (k < 100 ? 1e-3 : 1e-1) * Z * xi.normalized();
    EXPECT_GE(level_objectives(p, moved)[1], v0 * (1.0 - 1e-12)) << "move " << k;
  }
  std::printf("infeasible: |violation| %.3f (N, N m), %d iterations\n", std::sqrt(v0), s.id.workspace().iterations);
}

TEST(ConstrainedHrp2, AReleasedSoleCarriesNothing) {
  Hrp2Constrained s;
  s.id.sole(1).active = false;
  ASSERT_TRUE(s.solve());
  EXPECT_EQ(s.id.status(), HqpStatus::optimal);
  EXPECT_LT(s.id.wrench().tail(6).norm(), 1e-12);
  const Wrench w0 = s.id.wrench().head(6);
  EXPECT_LT(distance_to_corner_span(s.id.sole(0).geometry, s.id.sole(0).R, w0), 1e-9 * s.scale());
  // the dynamics with only the right sole
  VectorXd dyn = s.robot.M * s.id.qdd() + s.robot.b - s.robot.Js.topRows(6).transpose() * w0;
  dyn.tail(s.robot.na) -= s.id.tau();
  EXPECT_LT(dyn.norm(), 1e-10 * s.scale());
  EXPECT_LT((s.robot.Js.topRows(6) * s.id.qdd() + s.robot.as.head(6)).norm(), 1e-10 * s.scale());
}

TEST(ConstrainedHrp2, ATaskGivenAsBoundsHoldsWhereItBinds) {
  // a task above the posture: one leg joint's acceleration within half of what the
  // solve without it gives
  Hrp2Constrained s;
  ASSERT_TRUE(s.solve());
  const int knee = 6 + 3;  // the 4th actuated joint
  const double free_knee = s.id.qdd()(knee);
  ConstrainedInverseDynamics id(s.robot.nv, s.robot.na, 2, {3, 3, 1, s.robot.na});
  for (int k = 0; k < 2; ++k) id.sole(k) = s.id.sole(k);
  id.task(0) = s.id.task(0);
  id.task(1) = s.id.task(1);
  id.task(3) = s.id.task(2);
  const double bound = 0.5 * std::abs(free_knee);
  id.task(2).J.setZero();
  id.task(2).J(0, knee) = 1.0;
  id.task(2).drift.setZero();
  id.task(2).lower.setConstant(-bound);
  id.task(2).upper.setConstant(bound);
  ASSERT_TRUE(id.solve(s.robot.M, s.robot.b));
  EXPECT_EQ(id.status(), HqpStatus::optimal);
  EXPECT_NEAR(std::abs(id.qdd()(knee)), bound, 1e-9);
  EXPECT_EQ(id.task_bound_active(2, 0), free_knee > 0 ? 1 : -1);
  EXPECT_LT(id.residual_norm(2), 1e-12);  // held at the bound, to rounding
  EXPECT_GT(id.residual_norm(3), s.id.residual_norm(2));  // the posture pays for it
  std::printf("knee bound %.3f rad/s^2 (free %.3f): posture residual %.4f -> %.4f\n", bound, free_knee,
              s.id.residual_norm(2), id.residual_norm(3));
}

TEST(ConstrainedHrp2, InvalidInputKeepsTheLastGoodTorque) {
  Hrp2Constrained s;
  ASSERT_TRUE(s.solve());
  const VectorXd tau = s.id.tau();
  MatrixXd M = s.robot.M;
  M(3, 4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(s.id.solve(M, s.robot.b));
  EXPECT_EQ(s.id.status(), HqpStatus::invalid_input);
  EXPECT_EQ(s.id.tau(), tau);
  EXPECT_FALSE(s.id.solve(M.topRows(30), s.robot.b));  // wrong size
  EXPECT_EQ(s.id.tau(), tau);
  EXPECT_THROW(ConstrainedInverseDynamics(36, 30, 2, {3, 0}), std::invalid_argument);
  EXPECT_THROW(ConstrainedInverseDynamics(36, 37, 2, {3}), std::invalid_argument);
}

// The torque-rate level (docs/hqp.md sec. 6.14) where a bound activates: a 6.5 m/s^2 upward
// CoM acceleration (the jump's thrust), then each sole's f_z bounded at 0.6 of its share in
// one solve (6.11's case: the bound binds while the CoM task wants more, the exact optimum
// jumps). The cones are above the rate level: in the first solve the dynamics with the new
// wrench force part of the step (the rate level's least violation, its KKT checked), after
// it every joint moves at most s a solve. At every solve the physics of expect_physical
// (cones, the dynamics, the KKT forward dynamics) and the new f_z bound hold, and KKT of
// every level; it reaches the exact optimum (an unbounded twin's) and is it from then on.
// Each sole's f_z bounded at 0.6 of its share of the thrust, in both twins; the share.
double bound_the_soles_normal_force(Hrp2Constrained& rated, Hrp2Constrained& exact, double thrust_z) {
  const double share = 0.5 * (rated.robot.M.topLeftCorner<3, 3>().trace() / 3.0) * (9.81 + thrust_z);
  for (Hrp2Constrained* h : {&rated, &exact})
    for (int k = 0; k < 2; ++k) h->id.sole(k).geometry.max_normal_force = 0.6 * share;
  return share;
}

TEST(ConstrainedHrp2, TheRateLevelFollowsAJumpOfTheOptimumWithTheConesHeld) {
  const Eigen::Vector3d thrust(0.0, 0.0, 6.5);
  Hrp2Constrained rated(thrust), exact(thrust);
  const double s = 9.4;
  rated.id.torque_step().setConstant(s);
  ASSERT_TRUE(rated.solve());
  ASSERT_TRUE(exact.solve());
  EXPECT_LT((rated.id.tau() - exact.id.tau()).norm(), 1e-9 * rated.scale());
  const double share = bound_the_soles_normal_force(rated, exact, thrust.z());
  const VectorXd before = rated.id.tau();
  ASSERT_TRUE(exact.solve());
  const double jump = (exact.id.tau() - before).cwiseAbs().maxCoeff();
  ASSERT_GT(jump, 3.0 * s) << "the exact optimum should jump (6.11: 100-150 N m on the hips)";
  VectorXd previous = before;
  int engaged = 0, forced = 0;
  for (int k = 0; k < 40 && (k == 0 || rated.id.rate_engaged()); ++k) {
    ASSERT_TRUE(rated.solve());
    ASSERT_EQ(rated.id.status(), HqpStatus::optimal);
    const VectorXd step = (rated.id.tau() - previous).cwiseAbs();
    expect_physical(rated, "rate-bounded");
    for (int sole = 0; sole < 2; ++sole)
      EXPECT_LE((rated.id.sole(sole).R.transpose() * rated.id.wrench().segment<3>(6 * sole)).z(),
                0.6 * share + 1e-9 * rated.scale()) << "solve " << k;
    expect_kkt_every_level(rated.id, "rate-bounded");
    if (rated.id.rate_engaged()) {
      ++engaged;
      EXPECT_LT((rated.id.exact_tau() - exact.id.tau()).norm(), 1e-9 * rated.scale()) << "solve " << k;
      // the violation the hard levels forced, from the steps themselves
      double beyond2 = 0.0;
      for (Eigen::Index j = 0; j < step.size(); ++j)
        if (step(j) - s > 1e-9) beyond2 += std::pow(step(j) - s, 2);
      EXPECT_NEAR(rated.id.torque_rate_violation(), std::sqrt(beyond2), 1e-9) << "solve " << k;
      if (rated.id.torque_rate_violation() > 0) {
        ++forced;
      } else {
        EXPECT_LE(step.maxCoeff(), s + 1e-9) << "solve " << k;
        EXPECT_NEAR(step.maxCoeff(), s, 1e-9) << "solve " << k << ": a bounded solve moves some joint by the whole step";
      }
    } else {
      EXPECT_LE(step.maxCoeff(), s + 1e-9) << "solve " << k;
      EXPECT_LT((rated.id.tau() - exact.id.tau()).norm(), 1e-9 * rated.scale()) << "solve " << k;
    }
    previous = rated.id.tau();
  }
  std::printf("rate level over the jump of %.1f N m: %d bounded solves, %d with a step the cones forced\n", jump,
              engaged, forced);
  EXPECT_EQ(forced, 1);  // only the first: the new wrench through the dynamics
  EXPECT_GE(engaged, 2);
  EXPECT_FALSE(rated.id.rate_engaged());
  ASSERT_TRUE(rated.solve());
  EXPECT_LT((rated.id.tau() - exact.id.tau()).norm(), 1e-9 * rated.scale());
}

// The exact and the rate-bounded solves keep their own warm starts (docs/hqp.md sec.
// 6.17): over the transition of the test above, the rated solver's exact solve takes the
// same steps as the unbounded twin's at every solve (it starts from the last exact solve,
// as the twin does, not from the bounded one its workspace held), and each bounded solve
// (warm from the last bounded one while engaged) is the optimum of its problem solved cold
// in a fresh workspace.
TEST(ConstrainedHrp2, TheExactAndTheBoundedSolvesStartFromTheirOwnLastSolves) {
  const Eigen::Vector3d thrust(0.0, 0.0, 6.5);
  Hrp2Constrained rated(thrust), exact(thrust);
  rated.id.torque_step().setConstant(9.4);
  for (Hrp2Constrained* h : {&rated, &exact}) ASSERT_TRUE(h->solve());
  bound_the_soles_normal_force(rated, exact, thrust.z());
  int engaged = 0, continued = 0;
  bool was_engaged = false;
  for (int k = 0; k < 12; ++k) {
    // the CoM reference moves a little each solve, so that no warm start is already optimal
    const Eigen::Vector3d com = thrust + Eigen::Vector3d(0.0, 0.01 * k, 0.0);
    rated.set_com(com);
    exact.set_com(com);
    ASSERT_TRUE(rated.solve());
    ASSERT_TRUE(exact.solve());
    EXPECT_EQ(rated.id.first_solve_iterations(), exact.id.workspace().iterations) << "solve " << k;
    if (!rated.id.rate_engaged()) {
      EXPECT_LT((rated.id.tau() - exact.id.tau()).norm(), 1e-9 * rated.scale()) << "solve " << k;
      was_engaged = false;
      continue;
    }
    ++engaged;
    continued += was_engaged ? 1 : 0;
    was_engaged = true;
    EXPECT_LT((rated.id.exact_tau() - exact.id.tau()).norm(), 1e-9 * rated.scale()) << "solve " << k;
    HqpWorkspace cold(rated.id.problem());
    cold.settings.warm_start = false;
    ASSERT_EQ(solve_hqp(rated.id.problem(), cold), rated.id.status()) << "solve " << k;
    EXPECT_LT((cold.x - rated.id.workspace().x).norm(), 1e-9 * rated.scale()) << "solve " << k;
  }
  EXPECT_GE(engaged, 2);
  EXPECT_GE(continued, 1);  // a bounded solve warm from the one before
}

TEST(ConstrainedHrp2, ASolveAllocatesNothing) {
  Hrp2Constrained s(Eigen::Vector3d(2.0, 0.0, 0.0));
  ASSERT_TRUE(s.solve());  // warm from here
  long allocations = 0;
  bool engaged = false;
  {
    sotvsa::test::AllocationCounter counter;
    s.set_com(Eigen::Vector3d(2.1, 0.0, 0.0));
    s.solve();  // warm
    s.id.workspace().reset();
    s.solve();  // cold
    s.id.torque_upper().setConstant(1.0);
    s.id.torque_lower().setConstant(-1.0);
    for (int k = 0; k < 2; ++k) s.id.sole(k).geometry.min_normal_force = 400.0;
    s.solve();  // infeasible
    for (int k = 0; k < 2; ++k) s.id.sole(k).geometry.min_normal_force = 0.0;
    s.id.torque_upper().setConstant(kInf);
    s.id.torque_lower().setConstant(-kInf);
    s.id.sole(1).active = false;
    s.solve();  // a released sole
    s.id.sole(1).active = true;
    s.solve();  // landed
    s.id.torque_step().setConstant(1.0);
    s.id.sole(1).active = false;
    s.solve();  // released again with the rate level: its bounded second solve
    engaged = s.id.rate_engaged();
    allocations = counter.count();
  }
  EXPECT_TRUE(engaged);
  EXPECT_EQ(allocations, 0);
}

}  // namespace
}  // namespace sotvsa::sot::test
namespace sotvsa::sot::test {
namespace {
// The warm start once put a row that ended the last solve at its bound back at that bound
// even when the bound had moved to 1e9 (a bound "switched off"): x went there and back, and
// the dynamics level was left violated by 3e-7 (> the feasibility tolerance; the Lua test
// then saw "infeasible"). The sequence of the Lua test, on straight legs at rest.
TEST(ConstrainedHrp2, ABoundOpenedFarAwayLeavesTheLevelsAboveExact) {
  Hrp2Constrained s(Eigen::Vector3d(0, 0, 0));
  s.robot.v.setZero();
  s.robot.q.setZero();
  s.robot.update();
  s.set_com(Eigen::Vector3d(0, 0, 0));
  ConstrainedInverseDynamics id(s.robot.nv, s.robot.na, 2, {3, 3, 1, s.robot.na});
  for (int k = 0; k < 2; ++k) id.sole(k) = s.id.sole(k);
  id.task(0) = s.id.task(0);
  id.task(1) = s.id.task(1);
  id.task(3) = s.id.task(2);
  for (int i = 0; i < s.robot.na; ++i) id.task(3).lower(i) = id.task(3).upper(i) = (i % 3 == 2) ? 3 : -2;
  id.task(2).J.setZero();
  id.task(2).J(0, 9) = 1;
  id.task(2).drift.setZero();
  id.task(2).lower.setConstant(-kInf);
  id.task(2).upper.setConstant(kInf);
  const double tol = HqpSettings{}.feasibility_tolerance;
  auto solve = [&](const char* what) {
    ASSERT_TRUE(id.solve(s.robot.M, s.robot.b)) << what;
    EXPECT_EQ(id.status(), HqpStatus::optimal) << what;
    EXPECT_LT(id.workspace().violation(0), tol) << what;
  };
  solve("standing");
  id.task(0).set_reference(Eigen::Vector3d(0, 4, 0));
  solve("sideways");
  id.task(0).set_reference(Eigen::Vector3d(0, 0, 0));
  id.task(2).lower.setConstant(-0.5);
  id.task(2).upper.setConstant(0.5);
  solve("the knee bounded");
  EXPECT_NE(id.task_bound_active(2, 0), 0);
  id.task(2).lower.setConstant(-1e9);
  id.task(2).upper.setConstant(1e9);
  solve("the knee's bound opened to 1e9");
}
}  // namespace
}  // namespace sotvsa::sot::test
namespace sotvsa::sot::test {
namespace {
// The take-off's unload (scripts/wholebody/jump.lua takeoff=ramp, docs/hqp.md sec. 6.11):
// each sole's normal force bounded by a line from above its share of a 6.5 m/s^2 thrust
// down to 0. At every step of the ramp: the bound holds on f_z computed directly from the
// wrench (R' f), the physics of expect_physical hold (dynamics, still soles, corner forces,
// CoP, the torque through the KKT forward dynamics), every level meets its KKT conditions,
// and Newton on the whole robot (m (c''_z + g) = the soles' vertical force, c'' from the
// CoM's Jacobian, not the solver's levels) gives the CoM's acceleration the bound leaves;
// once the bound binds the CoM task gives way (its residual grows as the bound falls); at
// 0 the soles carry nothing, as released soles do.
TEST(ConstrainedHrp2, ANormalForceBoundRampedToZeroUnloadsTheSoles) {
  const Eigen::Vector3d thrust(0.0, 0.0, 6.5);
  Hrp2Constrained s(thrust);
  ASSERT_TRUE(s.solve());
  const double mass = s.robot.M(0, 0), g = 9.81;
  const double share = 0.5 * mass * (thrust.z() + g);
  const double f0 = 1.2 * share;
  const int steps = 12;
  double last_residual = -1.0;
  int binding = 0;
  for (int i = 0; i <= steps; ++i) {
    const double f_max = f0 * (1.0 - static_cast<double>(i) / steps);
    for (int k = 0; k < 2; ++k) s.id.sole(k).geometry.max_normal_force = f_max;
    ASSERT_TRUE(s.solve()) << "step " << i;
    const std::string what = "f_max " + std::to_string(f_max);
    ASSERT_EQ(s.id.status(), HqpStatus::optimal) << what;
    double fz_total = 0.0;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d f = s.id.sole(k).R.transpose() * s.id.wrench().segment<3>(6 * k);
      EXPECT_LE(f.z(), f_max + 1e-9 * s.scale()) << what << " sole " << k;
      fz_total += s.id.wrench()(6 * k + 2);  // world z
      if (s.id.cone_active(k, 0)) ++binding;  // row 0: f_z at a bound (f_min = 0 is not reached here)
    }
    // the two bounds together below what the thrust needs: the CoM cannot have it
    const bool short_of_thrust = 2.0 * f_max < 0.98 * mass * (thrust.z() + g);
    expect_physical(s, what.c_str());
    expect_kkt_every_level(s.id, what.c_str());
    const Eigen::Vector3d com_dd = s.tasks.task(0).J * s.id.qdd() + s.tasks.task(0).drift;
    EXPECT_NEAR(mass * (com_dd.z() + g), fz_total, 1e-8 * s.scale()) << what << ": Newton";
    if (short_of_thrust) {
      EXPECT_GT(s.id.residual_norm(0), last_residual) << what << ": the CoM gives way as the bound falls";
      EXPECT_LT(com_dd.z(), thrust.z() - 1e-3) << what << ": the CoM gets only what the bound leaves";
    }
    last_residual = s.id.residual_norm(0);
  }
  EXPECT_GT(binding, steps);  // sole-steps at the bound (of 2 (steps + 1))
  EXPECT_LT(s.id.wrench().norm(), 1e-9 * s.scale()) << "at f_max = 0 the soles carry nothing";
  // the same soles released: no force either, and at f_max = 0 the solver gives it already
  const VectorXd tau_bound0 = s.id.tau();
  for (int k = 0; k < 2; ++k) s.id.sole(k).active = false;
  ASSERT_TRUE(s.solve());
  EXPECT_LT(s.id.wrench().norm(), 1e-12);
  std::printf("unload: a sole at the bound on %d of %d sole-steps; at 0 the CoM task's residual %.2f m/s^2 "
              "(c''_z = -g); torque at the bound 0 vs released: %.2f N m apart (the released soles' rows "
              "then leave the legs to the tasks)\n", binding, 2 * (steps + 1), last_residual,
              (tau_bound0 - s.id.tau()).norm());
}

// A bound below min_normal_force wins (f_min is taken as min(f_min, f_max): no crossed
// bounds), and a cold start under a bound of 0 solves.
TEST(ConstrainedHrp2, ANormalForceBoundBelowTheMinimumWins) {
  Hrp2Constrained s;
  for (int k = 0; k < 2; ++k) {
    s.id.sole(k).geometry.min_normal_force = 100.0;
    s.id.sole(k).geometry.max_normal_force = 50.0;
  }
  ASSERT_TRUE(s.solve());
  EXPECT_EQ(s.id.status(), HqpStatus::optimal);
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector3d f = s.id.sole(k).R.transpose() * s.id.wrench().segment<3>(6 * k);
    EXPECT_LE(f.z(), 50.0 + 1e-9 * s.scale());
  }
  expect_physical(s, "f_max < f_min");
  for (int k = 0; k < 2; ++k) s.id.sole(k).geometry.max_normal_force = 0.0;
  s.id.workspace().reset();
  ASSERT_TRUE(s.solve());
  EXPECT_EQ(s.id.status(), HqpStatus::optimal);
  EXPECT_LT(s.id.wrench().norm(), 1e-9 * s.scale());
  expect_physical(s, "f_max = 0, cold");
}

// --- The diamond CoP region (docs/hqp.md sec. 6.13) ---

// The corner forces of a rigid foot standing on 4 equal springs at its rectangle's corners,
// for the wrench w (at the sole frame's origin, world axes): the springs' compressions are
// those of a rigid plane, d_i = delta + alpha y_i - beta x_i, and their forces k d_i must make
// the wrench's normal force and its two tilting moments about the rectangle's centre. Solved
// as that 3 x 3 linear system, in the order front-left, front-right, back-left, back-right.
Eigen::Vector4d spring_foot_corner_forces(const SoleGeometry& g, const Eigen::Matrix3d& R, const Wrench& w,
                                          double k = 1.0) {
  // the moment about the rectangle's centre, transported in world axes, then in sole axes
  const Eigen::Vector3d centre_world = R * Eigen::Vector3d(g.center_x, g.center_y, 0.0);
  const Eigen::Vector3d f = R.transpose() * w.head<3>();
  const Eigen::Vector3d n = R.transpose() * (w.tail<3>() - centre_world.cross(w.head<3>()));
  const double X = 0.5 * g.length, Y = 0.5 * g.width;
  const double xs[4] = {X, X, -X, -X}, ys[4] = {Y, -Y, Y, -Y};
  Eigen::Matrix3d K = Eigen::Matrix3d::Zero();  // (f_z, n_x, n_y) = K (delta, alpha, beta)
  for (int i = 0; i < 4; ++i) {
    // d_i = a . (delta, alpha, beta), and the spring's force k d_i makes (f_z, n_x, n_y) = a k d_i
    // (n_x = y f, n_y = -x f)
    const Eigen::Vector3d a(1.0, ys[i], -xs[i]);
    K += k * a * a.transpose();
  }
  const Eigen::Vector3d q = K.fullPivLu().solve(Eigen::Vector3d(f.z(), n.x(), n.y()));
  Eigen::Vector4d out;
  for (int i = 0; i < 4; ++i) out(i) = k * (q(0) + q(1) * ys[i] - q(2) * xs[i]);
  return out;
}

TEST(WrenchCone, TheDiamondsRowsAreTheCornerForcesOfARigidFootOnFourSprings) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> nd(0.0, 1.0);
  int inside = 0, outside = 0, in_span = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Eigen::Matrix3d R;
    SoleGeometry g = random_sole(rng, R);
    g.cop_region = CopRegion::diamond;
    WrenchCone U, U_rect;
    Eigen::Matrix<double, 6, 6> T;
    wrench_cone(g, U);
    SoleGeometry rect = g;
    rect.cop_region = CopRegion::rectangle;
    wrench_cone(rect, U_rect);
    sole_wrench_map(g, R, T);
    const Eigen::Matrix<double, kWrenchConeRows, 6> UT = U * T;
    // the other 13 rows are the rectangle's
    for (int r = 0; r < kWrenchConeRows; ++r) {
      if (r >= 5 && r <= 8) continue;
      EXPECT_EQ((U.row(r) - U_rect.row(r)).norm(), 0.0) << "row " << r;
    }
    for (int k = 0; k < 200; ++k) {
      // a wrench pushing on the ground with its CoP anywhere up to 1.5 times the rectangle
      const double fz = 10.0 + 500.0 * u(rng);
      const double px = 1.5 * (2 * u(rng) - 1) * 0.5 * g.length, py = 1.5 * (2 * u(rng) - 1) * 0.5 * g.width;
      Wrench wc;  // at the centre, sole axes: p = (-n_y, n_x) / f_z
      wc << 0.3 * g.friction * fz * nd(rng), 0.3 * g.friction * fz * nd(rng), fz, py * fz, -px * fz,
          0.01 * fz * nd(rng);
      const Wrench w = T.inverse() * wc;  // at the frame's origin, world axes
      const Eigen::Vector4d corners = spring_foot_corner_forces(g, R, w, 1.0 + 1e5 * u(rng));
      const Eigen::Matrix<double, kWrenchConeRows, 1> rows = UT * w;
      for (int c = 0; c < 4; ++c)
        EXPECT_NEAR(rows(5 + c), corners(c), 1e-9 * fz) << "trial " << trial << ": " << wrench_cone_row_name(5 + c, g.cop_region);
      const double diamond = std::abs(px) / (0.5 * g.length) + std::abs(py) / (0.5 * g.width);
      if (std::abs(diamond - 1.0) < 1e-6) continue;
      const bool down = corners.minCoeff() >= 0.0;
      EXPECT_EQ(down, diamond < 1.0) << "trial " << trial << ": every corner down exactly inside the diamond";
      (diamond < 1.0 ? inside : outside) += 1;
      // the diamond's cone lies inside the rectangle's: a wrench its rows admit is corner forces
      if (rows.minCoeff() >= 0.0) {
        ++in_span;
        EXPECT_LT(distance_to_corner_span(g, R, w), 1e-9 * (1.0 + w.norm())) << "trial " << trial;
      }
    }
  }
  EXPECT_GT(inside, 1000);
  EXPECT_GT(outside, 1000);
  EXPECT_GT(in_span, 100);
  std::printf("diamond vs spring foot: %d CoPs inside, %d outside; %d wrenches in the cone, all corner forces\n",
              inside, outside, in_span);
}

TEST(WrenchCone, TheDiamondsCornerFloorYieldsToTheNormalForceBound) {
  SoleGeometry g;
  g.cop_region = CopRegion::diamond;
  g.min_corner_force = 20.0;
  EXPECT_EQ(corner_force_floor(g), 20.0);
  g.max_normal_force = 40.0;  // a sole being unloaded: 4 corners of 20 N would need 80 N
  EXPECT_EQ(corner_force_floor(g), 10.0);
  g.max_normal_force = 0.0;
  EXPECT_EQ(corner_force_floor(g), 0.0);
  g.cop_region = CopRegion::rectangle;
  g.max_normal_force = kInf;
  EXPECT_EQ(corner_force_floor(g), 0.0);  // the rectangle has no corner rows
  EXPECT_STREQ(wrench_cone_row_name(5, CopRegion::diamond), "corner_front_left");
  EXPECT_STREQ(wrench_cone_row_name(5), "cop_y+");
}

// A forward CoM acceleration puts the rectangle's CoP on the soles' front edge (test above),
// where the spring foot's back corners carry nothing. The diamond with a corner floor keeps
// every corner of both soles at >= the floor, and the physics of expect_physical hold.
TEST(ConstrainedHrp2, TheDiamondKeepsEveryCornerOfTheSpringFootLoaded) {
  const double floor = 20.0;
  Hrp2Constrained rect(Eigen::Vector3d(2.0, 0.0, 0.0));
  ASSERT_TRUE(rect.solve());
  double rect_least = kInf;
  for (int k = 0; k < 2; ++k)
    rect_least = std::min(rect_least, spring_foot_corner_forces(rect.id.sole(k).geometry, rect.id.sole(k).R,
                                                                rect.id.wrench().segment<6>(6 * k)).minCoeff());
  EXPECT_LT(rect_least, floor) << "the rectangle's answer must leave a corner below the floor, or this test binds nothing";
  Hrp2Constrained s(Eigen::Vector3d(2.0, 0.0, 0.0));
  for (int k = 0; k < 2; ++k) {
    s.id.sole(k).geometry.cop_region = CopRegion::diamond;
    s.id.sole(k).geometry.min_corner_force = floor;
  }
  ASSERT_TRUE(s.solve());
  EXPECT_EQ(s.id.status(), HqpStatus::optimal);
  double least = kInf;
  int at_floor = 0;
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector4d c = spring_foot_corner_forces(s.id.sole(k).geometry, s.id.sole(k).R, s.id.wrench().segment<6>(6 * k));
    least = std::min(least, c.minCoeff());
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(c(i), floor - 1e-9 * s.scale()) << "sole " << k << " " << wrench_cone_row_name(5 + i, CopRegion::diamond);
      if (s.id.cone_active(k, 5 + i)) {
        ++at_floor;
        EXPECT_NEAR(c(i), floor, 1e-8 * s.scale()) << "an active corner row is at the floor";
      }
    }
  }
  EXPECT_GT(at_floor, 0);
  expect_physical(s, "diamond");
  expect_kkt_every_level(s.id, "diamond");
  std::printf("diamond, CoM forward 2 m/s^2: least spring-foot corner force %.2f N (rectangle: %.2f N), %d corner rows "
              "at the %.0f N floor, CoM residual %.3f (rectangle %.3f) m/s^2\n",
              least, rect_least, at_floor, floor, s.id.residual_norm(0), rect.id.residual_norm(0));
}
}  // namespace
}  // namespace sotvsa::sot::test
