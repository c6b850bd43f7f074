// The residual of the double-support compliance fit and its Jacobian, shared by the
// Levenberg-Marquardt (hyperstatic_lm.hpp) and Newton (hyperstatic_newton.hpp) solvers.
//
// What it is for: on a hyperstatic support (two feet) the achieved compliance of task k
// is gamma_k = C_k D_Gamma C_k^T with C(Gamma) = J Z (H^T K H)^{-1} H^T K (K = 1/Gamma),
// and the fit minimises 1/2 ||r||^2 over the stacked levels,
//     r(Gamma) = Cv(C(Gamma)) Gamma - v,        Jr = d r / d Gamma = Cv(C(Gamma)).
// The one idea: d gamma / d Gamma_j = c_j c_j^T, so the same rows Cv(C) give both the
// residual and its Jacobian; one evaluation (a factor of H^T K H and two triangular
// solves with the tasks' m rows, support_lifting.hpp) yields C, Cv, r and Jr together.
//
// Usage: prepare() once per solve (J Z, constant over it), then evaluate(Gamma) at each
// trial; lifted(), rows(), residual() and jacobian() are those of the last Gamma
// evaluated, and the lifting's hyperstatic factor is left at it.
// Model/Data: sizes fixed at construction; prepare() and evaluate() allocate nothing.
#pragma once

#include "compliance/math/support_lifting.hpp"
#include "compliance/math/task_vech.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace sotvsa::compliance {

// Compliances stay above this in double support (K finite): rad/(N m), i.e. 1e12 N m/rad.
// C(Gamma) needs K = 1/Gamma; a box down to 0 (joints that can lock) is raised to it.
inline constexpr double kHyperstaticComplianceFloor = 1e-12;

class HyperstaticResidual {
public:
  // na joints; the tasks (sizes, scaling, weights), stacked in this order.
  HyperstaticResidual(int na, const std::vector<TaskVech>& tasks);

  // P = [J_1; J_2; ...] Z: lifting computed on a hyperstatic support; J[k]: m_k x nv.
  void prepare(const SupportLifting& lifting, const std::vector<const Eigen::MatrixXd*>& J) noexcept;
  // C(Gamma), Cv(C), r and Jr at Gamma (> 0); returns the cost 1/2 ||r||^2.
  double evaluate(SupportLifting& lifting, const std::vector<Eigen::VectorXd>& v, const Eigen::VectorXd& Gamma) noexcept;

  int tasks() const { return static_cast<int>(tasks_.size()); }
  const TaskVech& task(std::size_t k) const { return tasks_[k]; }
  // C_k(Gamma) (m_k x na) and Cv(C_k) (task k's rows of Jr): views into the stacked storage.
  Eigen::Block<const Eigen::MatrixXd> lifted(std::size_t k) const { return Call_.middleRows(task_row_[k], tasks_[k].m()); }
  Eigen::Block<const Eigen::MatrixXd> rows(std::size_t k) const { return Jr_.middleRows(row_[k], tasks_[k].rows()); }
  const Eigen::VectorXd& residual() const { return r_; }                // r, the levels stacked
  const Eigen::MatrixXd& jacobian() const { return Jr_; }               // Jr = Cv(C), stacked

private:
  std::vector<TaskVech> tasks_;
  std::vector<Eigen::Index> task_row_, row_;  // where task k starts in Call_ (its m rows), in Jr_ and r_
  Eigen::MatrixXd P_, X_, Call_;  // J Z stacked (sum m x nv storage), its workspace, C stacked
  Eigen::Index nz_ = 0;
  Eigen::MatrixXd Jr_;  // Cv(C_k) stacked
  Eigen::VectorXd r_;
};

}  // namespace sotvsa::compliance
