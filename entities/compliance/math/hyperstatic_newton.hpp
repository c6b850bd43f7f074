// Compliance of a robot on hyperstatic supports (two feet) by a box-constrained Newton
// method with the exact Hessian (compliance.md sec. 5; the derivation in
// entities/compliance/README.md, "Two feet").
//
// What it is for: the same problem as hyperstatic_lm.hpp, min 1/2 ||r(Gamma)||^2 over the
// box, r = Cv(C(Gamma)) Gamma - v, but on references that no Gamma reaches (a waist stiff
// in five directions, soft in one): the residual stays large, and Gauss-Newton (the
// Jacobian's J^T J alone, as in LM) lacks the term sum_i r_i d^2 r_i that then dominates
// the Hessian; LM crawled to its iteration cap with mu stuck (README, "Speed and limits").
// A large-residual least squares wants that term (Nocedal & Wright, Numerical
// Optimization, 2nd ed., sec. 10.3; Dennis, Gay & Welsch, NL2SOL, ACM TOMS 7(3), 1981,
// approximate it by a structured quasi-Newton update). Here it is exact and cheap:
//     d gamma / d Gamma_j             = c_j c_j^T
//     d^2 gamma / d Gamma_j d Gamma_k = W_jk (c_j c_k^T + c_k c_j^T) - 2 delta_jk K_j c_j c_j^T
// with W = K H (H^T K H)^{-1} H^T K (na x na, symmetric, shared by the tasks), so
//     Hess = Jr^T Jr + 2 W o Q - 2 diag(K o dg(Q)),   Q = sum_k C_k^T R_k C_k,
// R_k the m x m matrix of task k's residual (TaskVech::dual_matrix), o the Hadamard product.
//
// The method followed: Newton's step from the box QP of box_qp.hpp on the quadratic model
// with Hess + mu I (Levenberg's damping as a trust region: mu grows until the model is
// convex and the step is accepted by the ratio of actual to predicted decrease, shrinks
// after good steps; Nocedal & Wright sec. 4 and 10.3; Nielsen's update). Gamma stays
// > 0 by the box (floor 1e-12 if the box allows 0). Two additions (measured in
// docs/results.md): a rejected step is retried once, at the same damping, with the other
// model when that one predicted it better (NL2SOL's switch before shrinking the trust
// region); an accepted step that the model under-predicted (rho > 1.1, as the a + b/Gamma
// tail of a joint going soft gives) is extended, doubled while the cost falls.
// The stopping rule ends at the best residual, not at an iteration cap: a first-order
// point of the box problem, max_j |Gamma_j (proj grad)_j| <= tolerance * f (the relative
// change of the cost for a relative change of any free compliance, scale-free), or an
// exact fit (f below 1e-24 of 1/2 ||v||^2), or nothing left above rounding (a step or a
// decrease at rounding level). Newton converges quadratically there, so this takes a few
// iterations on unreachable and reachable references alike; the cap is a guard.
//
// Model/Data: sizes fixed at construction; solve() allocates nothing, throws nothing.
#pragma once

#include "compliance/math/box_qp.hpp"
#include "compliance/math/hyperstatic_residual.hpp"
#include "compliance/math/support_lifting.hpp"
#include "compliance/math/task_vech.hpp"

#include <Eigen/Core>

#include <vector>

namespace sotvsa::compliance {

struct NewtonSettings {
  int max_iterations = 50;              // a guard: the stopping rule ends the solve
  double stationarity_tolerance = 1e-9;  // max_j |Gamma_j (proj grad)_j| <= this * f
  double exact_fit = 1e-24;             // f <= this * 1/2 ||v||^2: the reference is reached
  double initial_damping = 1e-4;        // relative to the largest diagonal of Jr^T Jr
  bool extrapolate = true;              // after a step the model under-predicted, go further
  bool retry_other_model = true;        // a rejected step: retry once with the better-predicting model
};

enum class NewtonStop { stationary, exact_fit, rounding, iteration_limit };
const char* describe(NewtonStop stop);

class HyperstaticNewton {
public:
  // na joints; tasks (their sizes and weights).
  HyperstaticNewton(int na, const std::vector<TaskVech>& tasks, NewtonSettings settings = {});

  // As HyperstaticLm::solve: lifting computed on a hyperstatic support (its factor left
  // at the final Gamma, not its lift(): lifted() is C(Gamma) there); J[k]: m_k x nv; v[k]: the targets; Gamma: in, the start (clipped into the box);
  // out, the best iterate. Returns whether the stopping rule (not the cap) ended it.
  bool solve(SupportLifting& lifting, const std::vector<const Eigen::MatrixXd*>& J,
             const std::vector<Eigen::VectorXd>& v, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
             Eigen::VectorXd& Gamma) noexcept;

  int iterations() const { return iterations_; }
  int evaluations() const { return evaluations_; }  // of the cost, with the extrapolations
  double cost() const { return cost_; }  // 1/2 ||r||^2 at the solution
  Eigen::Block<const Eigen::MatrixXd> lifted(int k) const { return residual_.lifted(static_cast<std::size_t>(k)); }  // C_k(Gamma)
  NewtonStop stop() const { return stop_; }
  // After solve() (or hessian()): the gradient and the exact Hessian of the cost at Gamma.
  const Eigen::VectorXd& gradient() const { return g_; }
  const Eigen::MatrixXd& hessian() const { return B_; }
  // The cost, gradient and Hessian at Gamma (> 0) alone: for tests against differences.
  double derivatives(SupportLifting& lifting, const std::vector<const Eigen::MatrixXd*>& J,
                     const std::vector<Eigen::VectorXd>& v, const Eigen::VectorXd& Gamma) noexcept;

private:
  double evaluate(SupportLifting& lifting, const std::vector<Eigen::VectorXd>& v, const Eigen::VectorXd& Gamma) noexcept {
    ++evaluations_;
    return residual_.evaluate(lifting, v, Gamma);
  }
  void extrapolate(SupportLifting& lifting, const std::vector<Eigen::VectorXd>& v, const Eigen::VectorXd& hi, Eigen::VectorXd& Gamma) noexcept;
  void build_model(SupportLifting& lifting, const Eigen::VectorXd& Gamma) noexcept;

  int na_;
  NewtonSettings settings_;
  HyperstaticResidual residual_;  // r(Gamma) and Jr = Cv(C(Gamma))
  std::vector<Eigen::MatrixXd> R_, RC_;
  Eigen::MatrixXd A_, B_, Q_, W_, Hqp_, check_, no_equalities_;
  Eigen::VectorXd g_, gqp_, trial_, floor_lo_, K_, d_;
  BoxQp qp_;
  int iterations_ = 0, evaluations_ = 0;
  double cost_ = 0, scale_ = 1;
  NewtonStop stop_ = NewtonStop::stationary;
};

}  // namespace sotvsa::compliance
