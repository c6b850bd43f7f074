// The whole-body problem of issue #15 as a hierarchical QP, on the HRP-2-sized model
// standing in half-sitting on both feet, each sole as 4 corner points (docs/hqp.md sec. 5,
// docs/wholebody.md sec. 7-8):
//   unknowns x = (qdd, f): 36 + 24 = 60 (f: the corner forces ON the robot, world frame)
//   level 0, hard: base dynamics A_b qdd - Jc_b' f = -b_b (6), soles J_S qdd = -a_S (12),
//                  torque limits -tau_max <= A_a qdd + b_a - Jc_a' f <= tau_max (30, two-sided),
//                  linearised friction pyramids mu' f_z >= |f_x|, |f_y| (32 rows, mu' = 0.3/sqrt 2)
//   level 1: CoM (3) and chest orientation (3) accelerations
//   level 2: posture (30)
//   level 3: f = 0 (24): the internal forces' regularisation
// The torque limits are 0.9 |tau| of the solve without them (at least 10 Nm), so that the
// largest bind. Shared by bench_hqp.cpp and test_hqp_hrp2.cpp.
#pragma once

#include "hrp2_standing.hpp"

#include "sot/math/hierarchical_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace sotvsa::sot::test {

constexpr int kCorners = 8;

struct WholeBodyHqp {
  Hrp2Standing robot;
  WholeBodyInverseDynamics tasks{robot.nv, robot.na, 12, {3, 3, robot.na}};  // the task rows
  int nv = robot.nv, na = robot.na, nf = 3 * kCorners, n = nv + nf;
  HqpProblem problem{n, {18 + na + 4 * kCorners, 6, na, nf}};
  Eigen::MatrixXd Jc{nf, nv};  // corner Jacobian
  Eigen::VectorXd tau_max;
  Eigen::Vector3d com_dd{0.1, 0.0, 0.3};

  explicit WholeBodyHqp(bool torque_limits = true, bool friction = true) : friction_(friction) {
    std::mt19937 rng(1);
    std::normal_distribution<double> nd(0.0, 0.2);
    for (int k = 0; k < robot.nv; ++k) robot.v(k) = nd(rng);
    robot.update();
    robot.fill_tasks(tasks, com_dd, robot.R_chest);
    // corners of a 0.2 x 0.1 m sole, in the sole plane (world-aligned, feet flat)
    const double px[4] = {0.1, 0.1, -0.1, -0.1}, py[4] = {0.05, -0.05, 0.05, -0.05};
    for (int foot = 0; foot < 2; ++foot)
      for (int c = 0; c < 4; ++c) {
        const auto J = robot.Js.middleRows(6 * foot, 6);
        const Eigen::Vector3d p(px[c], py[c], 0.0);
        Eigen::Matrix3d P;
        P << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
        Jc.middleRows(3 * (4 * foot + c), 3) = J.topRows(3) - P * J.bottomRows(3);
      }
    tau_max.setConstant(na, std::numeric_limits<double>::infinity());
    fill();
    if (!torque_limits) return;
    HqpWorkspace ws(problem);
    solve_hqp(problem, ws);
    const Eigen::VectorXd tau = torque(ws.x);
    for (int j = 0; j < na; ++j) tau_max(j) = std::max(10.0, 0.9 * std::abs(tau(j)));
    fill();
  }
  bool friction_;

  Eigen::VectorXd torque(const Eigen::VectorXd& x) const {
    return robot.M.bottomRows(na) * x.head(nv) + robot.b.tail(na) - Jc.rightCols(na).transpose() * x.tail(nf);
  }

  // The formulation: the rows of every level from the dynamics and task quantities.
  void fill() {
    const double inf = std::numeric_limits<double>::infinity(), mu = 0.3 / std::sqrt(2.0);
    HqpLevel& L0 = problem.level(0);
    L0.hard = true;
    L0.A.setZero();
    L0.A.topLeftCorner(6, nv) = robot.M.topRows(6);
    L0.A.block(0, nv, 6, nf).noalias() = -Jc.leftCols(6).transpose();
    L0.lower.head(6) = -robot.b.head(6);
    L0.upper.head(6) = L0.lower.head(6);
    L0.A.block(6, 0, 12, nv) = robot.Js;
    L0.lower.segment(6, 12) = -robot.as;
    L0.upper.segment(6, 12) = L0.lower.segment(6, 12);
    L0.A.block(18, 0, na, nv) = robot.M.bottomRows(na);
    L0.A.block(18, nv, na, nf).noalias() = -Jc.rightCols(na).transpose();
    L0.lower.segment(18, na) = -tau_max - robot.b.tail(na);
    L0.upper.segment(18, na) = tau_max - robot.b.tail(na);
    for (int c = 0; c < kCorners; ++c) {
      const int r = 18 + na + 4 * c, f = nv + 3 * c;
      for (int axis = 0; axis < 2; ++axis)
        for (int sign = -1; sign <= 1; sign += 2) {  // mu' f_z + sign f_axis >= 0
          const int row = r + 2 * axis + (sign + 1) / 2;
          L0.A(row, f + axis) = sign;
          L0.A(row, f + 2) = mu;
          L0.lower(row) = friction_ ? 0.0 : -inf;
          L0.upper(row) = inf;
        }
    }
    HqpLevel& L1 = problem.level(1);
    L1.A.setZero();
    L1.A.topLeftCorner(3, nv) = tasks.task(0).J;
    L1.A.bottomLeftCorner(3, nv) = tasks.task(1).J;
    L1.lower.head(3) = tasks.task(0).ddx_ref - tasks.task(0).drift;
    L1.lower.tail(3) = tasks.task(1).ddx_ref - tasks.task(1).drift;
    L1.upper = L1.lower;
    HqpLevel& L2 = problem.level(2);
    L2.A.setZero();
    L2.A.leftCols(nv) = tasks.task(2).J;
    L2.lower = tasks.task(2).ddx_ref - tasks.task(2).drift;
    L2.upper = L2.lower;
    HqpLevel& L3 = problem.level(3);
    L3.A.setZero();
    L3.A.rightCols(nf).setIdentity();
    L3.lower.setZero();
    L3.upper.setZero();
  }
};

}  // namespace sotvsa::sot::test
