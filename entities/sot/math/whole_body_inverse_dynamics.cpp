#include "sot/math/whole_body_inverse_dynamics.hpp"

#include <stdexcept>
#include <string>

namespace sotvsa::sot {

WholeBodyInverseDynamics::WholeBodyInverseDynamics(int nv, int na, int contact_rows,
                                                   const std::vector<int>& task_sizes, HierarchySettings settings)
    : contact_(nv, na, contact_rows), hierarchy_(na, task_sizes, settings) {
  for (const int m : task_sizes) {
    AccelerationTask t;
    t.J.setZero(m, nv);
    t.drift.setZero(m);
    t.ddx_ref.setZero(m);
    tasks_.push_back(std::move(t));
    held_ddx_.push_back(Eigen::VectorXd::Zero(m));
    held_residual_.push_back(0.0);
  }
  weight_.setIdentity(na, na);
  tau_.setZero(na);
  qdd_.setZero(nv);
  f_.setZero(contact_rows);
}

bool WholeBodyInverseDynamics::solve(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                     const Eigen::Ref<const Eigen::VectorXd>& b,
                                     const Eigen::Ref<const Eigen::MatrixXd>& J_S,
                                     const Eigen::Ref<const Eigen::VectorXd>& a_S) {
  failure_ = Failure::contact_dynamics;
  if (!contact_.compute(A, b, J_S, a_S)) return false;
  for (int i = 0; i < tasks(); ++i) {
    const AccelerationTask& t = task(i);
    TaskLevel& level = hierarchy_.level(i);
    level.G.noalias() = t.J * contact_.B();
    level.mu = t.drift;
    level.mu.noalias() += t.J * contact_.qdd0();
    level.ddx_ref = t.ddx_ref;
  }
  switch (hierarchy_.settings().metric) {
    case Metric::support_consistent: hierarchy_.metric() = contact_.Phi(); break;
    case Metric::weighted: hierarchy_.metric() = weight_; break;
    case Metric::moore_penrose: break;
  }
  failure_ = Failure::hierarchy;
  if (!hierarchy_.solve()) return false;
  failure_ = Failure::none;
  tau_ = hierarchy_.tau();
  contact_.acceleration(tau_, qdd_);
  contact_.contact_force(tau_, f_);
  for (int i = 0; i < tasks(); ++i) {
    held_ddx_[static_cast<std::size_t>(i)] = hierarchy_.level(i).ddx;  // same size: no allocation
    held_residual_[static_cast<std::size_t>(i)] = hierarchy_.level(i).residual_norm;
  }
  return true;
}

}  // namespace sotvsa::sot
