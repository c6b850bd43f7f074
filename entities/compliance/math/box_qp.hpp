// A small dense convex QP with bounds and equalities, by a primal active-set method:
//     min 1/2 x^T H x - g^T x   s.t.   lo <= x <= hi,   E^T x = E^T x_start
// (compliance.md sec. 6). H is positive definite (the compliance LS adds eps I), E (n x
// ne, orthonormal columns, possibly none) holds the rows the higher-priority levels fixed.
//
// What it is for: least squares returns negative compliances whenever the reference lies
// outside the cone of the c_j c_j^T (80 % of random targets, and the paper's own foot
// reference); clipping them is not optimal. The box is [1/K_max, 1/K_min] per joint.
//
// The one idea: guess which bounds are active (the working set W), solve the equality-
// constrained QP with them fixed, and move toward that solution until a bound blocks (add
// it) or until there (check the multipliers of W; release the worst one). Each subproblem
// is solved on the free variables only, gathered into the top-left corner of n x n
// storage: one LLT of H_FF (nf x nf, in place) and one of the Schur complement
// E_F^T H_FF^{-1} E_F per iteration, nothing allocated.
// Separable variables (row i of H zero off the diagonal, row i of E zero: a joint that no
// task sees) are a 1-D QP each, x_i = clip(g_i / H_ii), set once and left out of the
// iterations: the compliance problems of a humanoid have many (arms, head on a task of
// the feet), and the LLTs' cost is cubic in what is left.
// Pitfalls the doc found, handled here: steps below a tolerance are zero; the working set
// starts empty (from a feasible x_start); a bound is added only when the step moves its
// variable (p_i != 0), which is exactly when it is independent of E and of W, so the
// working set never becomes degenerate and the method does not cycle.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <vector>

namespace sotvsa::compliance {

enum class QpStatus { optimal, iteration_limit, not_positive_definite };
const char* describe(QpStatus status);

class BoxQp {
public:
  explicit BoxQp(int n);

  int n() const { return n_; }

  // x: in, a feasible start (inside the box; it fixes E^T x); out, the optimum. E has n
  // rows and ne <= n orthonormal columns (an n x 0 block for none). Allocates nothing.
  // keep_working_set: start from the previous solve's final working set (the same E, and
  // x still on those bounds), e.g. to re-solve a problem whose g moved a little.
  QpStatus solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                 const Eigen::VectorXd& hi, const Eigen::Ref<const Eigen::MatrixXd>& E, Eigen::VectorXd& x,
                 bool keep_working_set = false) noexcept;

  int iterations() const { return iterations_; }
  // -1 at the lower bound, +1 at the upper, 0 free (the final working set).
  const std::vector<int>& active() const { return active_; }

private:
  int n_;
  int iterations_ = 0;
  std::vector<int> active_, free_;
  std::vector<char> separable_;
  Eigen::MatrixXd Hf_, Ef_, W_, S_;
  Eigen::VectorXd c_, p_, t_, nu_, z_, pf_;
};

}  // namespace sotvsa::compliance
