// Compliance of a robot on hyperstatic supports (two feet), by Levenberg-Marquardt
// (compliance.md sec. 5).
//
// What it is for: with more support rows than the free flyer (nz < na), the joint
// deflections are kinematically constrained and the springs share internal loads, so
//     gamma(Gamma) = C D_Gamma C^T,   C(Gamma) = J Z (H^T K H)^{-1} H^T K,   K = D_Gamma^{-1}
// is not linear in Gamma. No fixed lifting (e.g. J Z H^+) is right (errors >= 6e-3).
//
// The one idea: gamma is homogeneous of degree 1 in Gamma and d gamma / d Gamma_j =
// c_j c_j^T (c_j column j of C(Gamma)). So the Jacobian of the vectorised residual
// r(Gamma) = Cv(C(Gamma)) Gamma - v is Cv(C(Gamma)) itself: each LM step is the damped
// LS of the linear theory, rebuilt at the current Gamma, solved inside the box (the box QP
// of box_qp.hpp, rather than clipping the free step, which stalls at the bounds). Start it
// from the single-support solution (one foot), which is close.
//
// The levels are stacked into one LS here (soft priorities): strict priorities in double
// support are not implemented. Gamma must stay > 0 (K finite): the box's lower bound is
// raised to a tiny positive floor if it is 0.
#pragma once

#include "compliance/math/box_qp.hpp"
#include "compliance/math/hyperstatic_residual.hpp"
#include "compliance/math/support_lifting.hpp"
#include "compliance/math/task_vech.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <vector>

namespace sotvsa::compliance {

struct LmSettings {
  int max_iterations = 100;
  double step_tolerance = 1e-13;  // relative to max(Gamma)
  double initial_damping = 1e-3;  // relative to the largest diagonal of Jr^T Jr
  double cost_tolerance = 1e-12;  // stop when an accepted step lowers the cost by less (relative)
};

class HyperstaticLm {
public:
  // na joints; tasks (their sizes and weights); nv for the task Jacobians.
  HyperstaticLm(int nv, int na, const std::vector<TaskVech>& tasks, LmSettings settings = {});

  // lifting: computed on a hyperstatic support (changed: its factor is left at the final
  // Gamma, not its lift(): lifted() is C(Gamma) there). J[k]: m_k x nv; v[k]: the targets vech_w(T gamma_k* T).
  // Gamma: in, the start (inside the box); out, the solution. Returns whether it converged.
  // max_iterations >= 0 and cost_tolerance >= 0 replace the settings' (LM as the first
  // phase of a cold solve: Gauss-Newton's steps until they slow down, then Newton's).
  bool solve(SupportLifting& lifting, const std::vector<const Eigen::MatrixXd*>& J,
             const std::vector<Eigen::VectorXd>& v, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
             Eigen::VectorXd& Gamma, int max_iterations = -1, double cost_tolerance = -1) noexcept;

  int iterations() const { return iterations_; }
  double cost() const { return cost_; }  // 1/2 ||r||^2 at the solution
  Eigen::Block<const Eigen::MatrixXd> lifted(int k) const { return residual_.lifted(static_cast<std::size_t>(k)); }  // C_k(Gamma)

private:
  int na_;
  LmSettings settings_;
  HyperstaticResidual residual_;  // r(Gamma) and Jr = Cv(C(Gamma))
  Eigen::MatrixXd A_, JtJ_, no_equalities_;
  Eigen::VectorXd step_, trial_, floor_lo_;
  BoxQp qp_;
  Eigen::VectorXd g_;
  int iterations_ = 0;
  double cost_ = 0;
};

}  // namespace sotvsa::compliance
