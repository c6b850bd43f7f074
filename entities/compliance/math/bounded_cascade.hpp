// The bounded hierarchy of compliance least squares: a cascade of box QPs (compliance.md
// sec. 6).
//
// What it is for: physical compliances lie in [1/K_max, 1/K_min] per joint, and the
// unbounded hierarchy (null_space_hierarchy.hpp) often returns negative ones. Level k
// solves
//     min 1/2 ||Cv_k Gamma - v_k||^2 + eps_k/2 ||Gamma - Gamma_ref||^2
//     s.t. Gamma in the box,  E_{<k}^T Gamma = E_{<k}^T Gamma_{k-1}
// where E_{<k} is an orthonormal basis of the row space of the higher levels (from the
// hierarchy's analyse()). For a convex LS the optimal Cv_i Gamma is unique, so fixing it
// is exact: the higher levels keep their optimum. Gamma_{k-1} is a feasible warm start.
// A last level, min ||Gamma - Gamma_ref|| under all the task equalities, picks among the
// remaining optima the one nearest the reference (e.g. mid-range), which is more
// meaningful than the minimum norm (which pushes every joint toward rigid).
//
// The one idea: each level is a tiny dense QP (na <= 30): the primal active set of
// box_qp.hpp, warm-started, with a proximal term eps_k/2 ||Gamma - anchor||^2,
// eps_k = regularization * ||Cv_k||_2^2, making its Hessian positive definite. The anchor
// is the previous iterate and the level is re-solved `proximal_iterations` more times from
// its own answer (proximal-point iterations): the bias eps/(sigma^2 + eps) that a fixed
// eps leaves on the level's optimum (1e-8 relative on the top priority, measured) shrinks
// by that factor at each pass, so the top levels are met to rounding.
#pragma once

#include "compliance/math/box_qp.hpp"
#include "compliance/math/null_space_hierarchy.hpp"

#include <Eigen/Core>

#include <vector>

namespace sotvsa::compliance {

class BoundedCascade {
public:
  BoundedCascade(int na, double regularization = 1e-8, int proximal_iterations = 2);

  // hierarchy: analysed on the same Cv. lo <= Gamma_ref' <= hi where Gamma_ref' is
  // Gamma_ref clipped to the box (the start). Returns the first QP failure, if any
  // (the iterate stays feasible either way).
  QpStatus solve(const NullSpaceHierarchy& hierarchy, const std::vector<Eigen::MatrixXd>& Cv,
                 const std::vector<Eigen::VectorXd>& v, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                 const Eigen::VectorXd& Gamma_ref, Eigen::VectorXd& Gamma) noexcept;

  double regularization() const { return regularization_; }
  int iterations() const { return iterations_; }  // active-set iterations, all levels

private:
  int na_;
  double regularization_;
  int proximal_iterations_;
  int iterations_ = 0;
  BoxQp qp_;
  Eigen::MatrixXd H_;
  Eigen::VectorXd g0_, g_;
};

}  // namespace sotvsa::compliance
