// Bad sizes and values at setup are refused with std::invalid_argument messages that
// say which quantity, what was given and what is needed.
#include "compliance/math/box_qp.hpp"
#include "compliance/math/compliance_solver.hpp"
#include "compliance/math/support_lifting.hpp"
#include "compliance/math/task_vech.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <string>

namespace {

using namespace sotvsa::compliance;
using Eigen::MatrixXd;
using Eigen::VectorXd;

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no std::invalid_argument)";
}

TEST(Setup, TaskSizesAndWeightsAreChecked) {
  EXPECT_NE(message_of([] { TaskVech(0); }).find("task size must be >= 1, got 0"), std::string::npos);
  EXPECT_NE(message_of([] { TaskVech(6, VectorXd::Ones(3), MatrixXd::Ones(6, 6)); }).find("scaling has 3 entries, the task 6"),
            std::string::npos);
  EXPECT_NE(message_of([] { TaskVech(3, VectorXd::Ones(3), MatrixXd::Ones(2, 3)); }).find("weights are 2x3, the task needs 3x3"),
            std::string::npos);
  MatrixXd w = MatrixXd::Ones(3, 3);
  w(0, 1) = -1;
  EXPECT_NE(message_of([&] { TaskVech(3, VectorXd::Ones(3), w); }).find("symmetric"), std::string::npos);
  EXPECT_NE(message_of([] { unvech(VectorXd::Ones(5), 3); }).find("has 6 entries, got 5"), std::string::npos);
}

TEST(Setup, RobotSizesAreChecked) {
  EXPECT_NE(message_of([] { SupportLifting(5, 6, 6); }).find("nv (5) must be >= na (6)"), std::string::npos);
  EXPECT_NE(message_of([] { SupportLifting(12, 0, 6); }).find("na (actuated joints) must be >= 1"), std::string::npos);
  EXPECT_NE(message_of([] { ComplianceSolver(12, 6, 6, {}); }).find("at least one task"), std::string::npos);
}

TEST(Setup, BoundsAndReferenceAreChecked) {
  ComplianceSolver solver(9, 3, 6, {TaskVech(3)});
  EXPECT_NE(message_of([&] { solver.set_bounds(VectorXd::Zero(2), VectorXd::Ones(3)); }).find("need 3 entries each, got 2 and 3"),
            std::string::npos);
  EXPECT_NE(message_of([&] { solver.set_bounds(VectorXd::Ones(3), VectorXd::Zero(3)); }).find("0 <= min <= max"),
            std::string::npos);
  EXPECT_NE(message_of([&] { solver.set_stiffness_range(VectorXd::Zero(3), VectorXd::Ones(3)); }).find("0 < K_min <= K_max"),
            std::string::npos);
  EXPECT_NE(message_of([&] { solver.set_reference(VectorXd::Ones(4)); }).find("Gamma_ref needs 3 entries, got 4"),
            std::string::npos);
  // the stiffness range maps to the compliance box [1/K_max, 1/K_min]
  solver.set_stiffness_range(VectorXd::Constant(3, 10.0), VectorXd::Constant(3, 1000.0));
  EXPECT_DOUBLE_EQ(solver.lower_bound()[0], 1e-3);
  EXPECT_DOUBLE_EQ(solver.upper_bound()[0], 0.1);
}

}  // namespace
