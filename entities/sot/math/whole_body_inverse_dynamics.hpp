// Whole-body torque control: contact-consistent operational-space inverse dynamics with a
// strict task hierarchy (Geoffroy et al. 2014, sec. II-A/II-B; docs/wholebody.md sec. 10).
//
// The one idea: ContactDynamics turns the robot on its supports into affine maps of the
// torque (qdd = qdd_0 + B tau, f = f_0 + F tau); every task J_i qdd + a_i = e_i* becomes
// G_i tau + mu_i = e_i* with G_i = J_i B, mu_i = J_i qdd_0 + a_i; TorqueHierarchy solves
// those in priority order. The outputs are tau (na) and, for monitoring, the predicted
// qdd, the contact forces f (ON the robot: A qdd + b = S^T tau + J_S^T f) and each task's
// achieved acceleration and residual.
//
// Usage (sizes fixed once; the tick allocates nothing and throws nothing):
//   WholeBodyInverseDynamics id(nv, na, contact_rows, {3, 3, na});   // CoM, chest, posture
//   per tick: id.task(0).J = Jcom; id.task(0).drift = com_drift; id.task(0).ddx_ref = ...;
//             if (id.solve(M, b, J_S, a_S)) send(id.tau());  // else: id.tau() holds the last good one
#pragma once

#include "sot/math/contact_dynamics.hpp"
#include "sot/math/torque_hierarchy.hpp"

#include <Eigen/Core>

#include <vector>

namespace sotvsa::sot {

// One task as the caller fills it each tick.
struct AccelerationTask {
  Eigen::MatrixXd J;        // m x nv
  Eigen::VectorXd drift;    // m, Jdot qd
  Eigen::VectorXd ddx_ref;  // m, desired acceleration e*
};

class WholeBodyInverseDynamics {
public:
  // Throws std::invalid_argument naming a bad size.
  WholeBodyInverseDynamics(int nv, int na, int contact_rows, const std::vector<int>& task_sizes,
                           HierarchySettings settings = {});

  int nv() const { return contact_.nv(); }
  int na() const { return contact_.na(); }
  int contact_rows() const { return contact_.contact_rows(); }
  int tasks() const { return static_cast<int>(tasks_.size()); }
  AccelerationTask& task(int i) { return tasks_[static_cast<std::size_t>(i)]; }
  const AccelerationTask& task(int i) const { return tasks_[static_cast<std::size_t>(i)]; }
  // Damping of level i (0: none); takes effect at the next solve.
  void set_damping(int i, double lambda) { hierarchy_.level(i).damping = lambda; }
  // Variable damping of level i near singularities (TaskLevel::damping_max, _threshold).
  void set_variable_damping(int i, double lambda_max, double singular_threshold) {
    hierarchy_.level(i).damping_max = lambda_max;
    hierarchy_.level(i).damping_threshold = singular_threshold;
  }
  // W for Metric::weighted (na x na, SPD); ignored by the other metrics.
  Eigen::MatrixXd& weight() { return weight_; }

  // One tick: M (A), b, the stacked support Jacobian and drift. Returns false, and keeps
  // the last good tau, qdd and f, if A is not positive definite or a result is not finite.
  bool solve(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b,
             const Eigen::Ref<const Eigen::MatrixXd>& J_S, const Eigen::Ref<const Eigen::VectorXd>& a_S);
  // Which stage the last solve failed in (none after a good one).
  enum class Failure { none, contact_dynamics, hierarchy };
  Failure failure() const { return failure_; }

  const Eigen::VectorXd& tau() const { return tau_; }
  const Eigen::VectorXd& qdd() const { return qdd_; }
  const Eigen::VectorXd& contact_force() const { return f_; }
  // Task i's acceleration and residual under tau: those of the last good solve, so that
  // after a failed one they still describe the torque that is held.
  const Eigen::VectorXd& task_acceleration(int i) const { return held_ddx_[static_cast<std::size_t>(i)]; }
  double residual_norm(int i) const { return held_residual_[static_cast<std::size_t>(i)]; }
  const ContactDynamics& contact() const { return contact_; }
  const TorqueHierarchy& hierarchy() const { return hierarchy_; }

private:
  Failure failure_ = Failure::none;
  ContactDynamics contact_;
  TorqueHierarchy hierarchy_;
  std::vector<AccelerationTask> tasks_;
  Eigen::MatrixXd weight_;
  Eigen::VectorXd tau_, qdd_, f_;
  std::vector<Eigen::VectorXd> held_ddx_;
  std::vector<double> held_residual_;
};

}  // namespace sotvsa::sot
