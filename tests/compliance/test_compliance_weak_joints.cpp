// Joints too weak for a level (weak_joints.hpp, docs/compliance.md sec. 13): the columns
// dropped against their closed form, the strict problem's flip and its cure on a two-joint
// fixed base (closed forms), and HRP-2's landing with levers of microns: K* steady with the
// threshold, erratic without.
#include "hrp2_scenarios.hpp"

#include "compliance/math/compliance_solver.hpp"
#include "compliance/math/weak_joints.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace {

using namespace sotvsa::compliance;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// Reach = ||column|| x range; the largest here is column 0's, 2 x 1.
TEST(DropWeakJoints, ZeroesExactlyTheColumnsBelowTheThreshold) {
  MatrixXd Cv(2, 4);
  Cv << 2, 0, 1e-3, 0,  //
      0, 0, 0, 3e-4;
  const VectorXd lo = VectorXd::Zero(4), hi = (VectorXd(4) << 1, 1, 1, 10).finished();
  // reaches 2, 0, 1e-3, 3e-3: relative 1, 0, 5e-4, 1.5e-3
  MatrixXd a = Cv;
  EXPECT_EQ(drop_weak_joints(a, lo, hi, 1e-3), 1);  // joint 2 only (joint 1 is already 0)
  EXPECT_EQ(a.col(2).norm(), 0);
  EXPECT_EQ(a.col(3), Cv.col(3));  // its range makes it count: 3e-4 x 10
  EXPECT_EQ(a.col(0), Cv.col(0));
  MatrixXd b = Cv;
  EXPECT_EQ(drop_weak_joints(b, lo, hi, 2e-3), 2);
  EXPECT_EQ(b.col(3).norm(), 0);
  MatrixXd c = Cv;
  EXPECT_EQ(drop_weak_joints(c, lo, hi, 0), 0);
  EXPECT_EQ(c, Cv);
}

// A fixed base, two joints, two 1-D levels: level 0 gamma_0 = Gamma_0 + e^2 Gamma_1 asked
// softer than any Gamma in the box gives (out of reach), level 1 gamma_1 = Gamma_1 asked
// stiff (0). The strict hierarchy: Gamma_0 = hi, and Gamma_1 = hi for every e != 0 (level 0
// gains e^2 (hi - lo) from it) but lo at e = 0 (level 1's choice): K_1 jumps over its whole
// range where the lever e crosses 0. With the threshold, a joint whose reach e^2 (hi - lo)
// is below threshold x (hi - lo) of joint 0 is level 1's: Gamma_1 = lo, continuous, and
// level 0 gives up e^2 (hi - lo) <= threshold (hi - lo) of its fit (closed forms). At a
// lever of 1e-6 the strict solve is not even its own optimum: eps decides.
TEST(WeakJoints, ALeverThroughTheAxisNoLongerFlipsTheStiffness) {
  const double K_min = 100, K_max = 2000, lo = 1 / K_max, hi = 1 / K_min, tau = 1e-8;
  const MatrixXd gamma0 = MatrixXd::Constant(1, 1, 1.0), gamma1 = MatrixXd::Zero(1, 1);  // 1: far out of reach
  for (double threshold : {0.0, tau}) {
    ComplianceSettings s;
    s.weak_joint_threshold = threshold;
    ComplianceSolver solver(2, 2, 0, {TaskVech(1), TaskVech(1)}, s);
    solver.set_stiffness_range(VectorXd::Constant(2, K_min), VectorXd::Constant(2, K_max));
    const MatrixXd JS(0, 2);
    for (double e : {0.0, 1e-6, 3e-5, 1e-3, 1e-1}) {
      const MatrixXd J0 = (MatrixXd(1, 2) << 1, e).finished(), J1 = (MatrixXd(1, 2) << 0, 1).finished();
      ASSERT_EQ(solver.solve(JS, {&J0, &J1}, {&gamma0, &gamma1}), ComplianceStatus::ok);
      const VectorXd& G = solver.compliance();
      const bool weak = e * e < threshold;  // reach ratio e^2 (hi - lo) / (hi - lo)
      const double expected = (e == 0 || weak) ? lo : hi;
      std::printf("[measured] threshold %g, lever %g: K_1 = %.0f (strict optimum %.0f)\n", threshold, e, 1 / G[1], 1 / expected);
      // strict, lever 1e-6: level 0's gain e^2 (hi - lo) ~ 1e-14 is below the QP's eps
      // regularisation, which decides K_1 (180 measured): what the threshold takes away
      if (threshold == 0 && e > 0 && e * e < 1e-10) continue;
      EXPECT_NEAR(G[0], hi, 1e-15);
      EXPECT_NEAR(G[1], expected, 1e-12 * hi) << "lever " << e << ", threshold " << threshold;
      EXPECT_EQ(solver.weak_joints_dropped(), weak && e != 0 ? 1 : 0);
      // what level 0 gave up against the strict optimum (both joints soft): e^2 (hi - lo)
      const double loss = (hi + e * e * hi) - solver.achieved(0)(0, 0);
      EXPECT_NEAR(loss, weak ? e * e * (hi - lo) : 0, 1e-12 * hi);  // the QP's eps bias: 4.5e-15 measured
      EXPECT_LE(loss, threshold * (hi - lo) + 1e-12 * hi);
    }
  }
}

// HRP-2 on the waist (the jump's stage: four 6-D tasks, each sole soft along z first, its
// full reference second; AwAS [115, 1843], the knees [180, 447] as the landing torque bounds
// them) over a landing's flexion with the legs swaying sideways by 1e-5 rad: the roll joints
// see the sole's z through levers of a few microns, which cross zero. Without the threshold
// the hip roll's K* wanders over its range between samples; with it every leg joint's K* is
// the same at every sample (the roll joints at K_max, level 1's stiff rotations) at 200 Hz
// and at 1600 Hz (the posture's steps 8 times smaller: no step at all).
struct SwayingLanding {
  compliance_test::hrp2_detail::Robot robot;
  std::vector<TaskVech> tasks;
  MatrixXd foot = compliance_test::hrp2_detail::diagonal({0, 0, 1 / 2000.0, 1 / 40000.0, 1 / 40000.0, 0});
  VectorXd K_min, K_max;
  SwayingLanding() {
    MatrixXd soft = MatrixXd::Zero(6, 6);
    soft(2, 2) = 1;
    for (int level = 0; level < 2; ++level)
      for (int f = 0; f < 2; ++f) tasks.emplace_back(6, six_d_scaling(0.2), level == 0 ? soft : MatrixXd::Ones(6, 6));
    K_min.resize(robot.na);
    K_max.resize(robot.na);
    for (int j = 0; j < robot.na; ++j) {
      const bool knee = robot.names[static_cast<std::size_t>(j) + 1].find("knee") != std::string::npos;
      K_min[j] = knee ? 180 : 115;
      K_max[j] = knee ? 447 : 1843;
    }
  }
  // The leg joints' Gamma (12) at each sample of 0.6 s at `rate`.
  std::vector<VectorXd> run(double rate, double threshold) {
    ComplianceSettings s;
    s.weak_joint_threshold = threshold;
    ComplianceSolver solver(robot.nv, robot.na, 6, tasks, s);
    solver.set_stiffness_range(K_min, K_max);
    std::vector<VectorXd> out;
    const int n = static_cast<int>(std::lround(rate * 0.6));
    for (int i = 0; i < n; ++i) {
      const double t = i / rate, u = t < 0.15 ? t / 0.15 : 1 - (t - 0.15) / 0.45;
      const double flex = 0.5 * std::pow(std::sin(0.5 * M_PI * u), 2), sway = 1e-5 * std::sin(2 * M_PI * t / 0.3);
      VectorXd q = robot.q0;
      for (const std::string side : {"r_", "l_"}) {
        q[robot.q_index(side + "knee")] += flex;
        q[robot.q_index(side + "hip_pitch")] -= 0.5 * flex;
        q[robot.q_index(side + "ankle_pitch")] -= 0.5 * flex;
        q[robot.q_index(side + "hip_roll")] += sway;
        q[robot.q_index(side + "ankle_roll")] -= sway;
      }
      sotvsa::dynamics::compute_joint_jacobians(robot.model, robot.data, q);
      const MatrixXd JS = robot.jacobian("waist"), Jr = robot.jacobian("r_sole"), Jl = robot.jacobian("l_sole");
      EXPECT_EQ(solver.solve(JS, {&Jr, &Jl, &Jr, &Jl}, {&foot, &foot, &foot, &foot}), ComplianceStatus::ok);
      out.push_back(solver.compliance().head(12));
    }
    return out;
  }
  // The largest change of a leg joint's Gamma between two samples, in its range.
  double worst_step(const std::vector<VectorXd>& G) const {
    double worst = 0;
    for (std::size_t i = 1; i < G.size(); ++i)
      for (int a = 0; a < 12; ++a) worst = std::max(worst, std::abs(G[i][a] - G[i - 1][a]) / (1 / K_min[a] - 1 / K_max[a]));
    return worst;
  }
};

TEST(WeakJoints, TheLandingsStiffnessIsSteadyWhenTheRollLeversAreMicrons) {
  SwayingLanding landing;
  const double strict = landing.worst_step(landing.run(200, 0));
  const std::vector<VectorXd> slow = landing.run(200, 1e-8), fast = landing.run(1600, 1e-8);
  const double step200 = landing.worst_step(slow), step1600 = landing.worst_step(fast);
  std::printf("[measured] largest K* step between samples, in the joint's range: strict %.3g; threshold 1e-8: %.3g at 200 Hz, %.3g at 1600 Hz\n",
              strict, step200, step1600);
  EXPECT_GT(strict, 0.05);  // the flips the threshold removes
  EXPECT_LT(step200, 1e-12);
  EXPECT_LT(step1600, 1e-12);
  // the roll joints (1, 5, 7, 11) at K_max, where the stiff rotations of level 1 put them
  for (int a : {1, 5, 7, 11}) EXPECT_NEAR(1 / slow[0][a], 1843, 1e-6) << "joint " << a;
}

TEST(WeakJoints, ThresholdOutsideItsRangeIsRefusedWithItsValue) {
  ComplianceSettings s;
  s.weak_joint_threshold = 1;
  try {
    ComplianceSolver solver(2, 2, 0, {TaskVech(1)}, s);
    FAIL() << "a threshold of 1 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("weak_joint_threshold must be in [0, 1)"), std::string::npos) << e.what();
  }
}

}  // namespace
