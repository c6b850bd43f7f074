// The vectorised compliance residual of one task: Cv Gamma - v = vech_w(T (J D_Gamma J^T - gamma*) T).
//
// What it is for: the compliance a task gets, gamma = J_{|S} D_Gamma J_{|S}^T =
// sum_j Gamma_j c_j c_j^T, is linear in Gamma. Keeping the upper triangle (a <= b) of the
// symmetric m x m matrix, with weight sqrt(2) on the off-diagonal entries, turns
// ||gamma - gamma*||_F into the 2-norm of m(m+1)/2 rows: Cv[(a,b), j] = w_ab c_aj c_bj
// (compliance.md sec. 2). Cv^T Cv = [[J^T J]] (the Hadamard square) with m(m+1)/2 rows
// instead of calJ's m^2, and a better-conditioned matrix than the normal equations.
//
// The one idea: scale and weight the entries BEFORE any least squares. The task scaling
// T = diag(t) (for a 6-D task t = (1,1,1, L,L,L), L a characteristic length, sec. 7) makes
// all entries m/N so their squares can be summed; the element-wise weight w_ab >= 0 says
// how much entry (a,b) matters (w_ab = 0: "don't care", which a 0 target does NOT mean).
// Row (a,b) thus carries sqrt(w_ab) * (a == b ? 1 : sqrt 2) * t_a * t_b.
//
// Order of the rows: column by column of the upper triangle, (0,0), (0,1), (1,1), (0,2), ...
// The same order is the plain vech of a symmetric matrix (vech(), unvech()).
#pragma once

#include <Eigen/Core>

#include <vector>

namespace sotvsa::compliance {

// A task's scaling and weights (constant once the task is declared).
class TaskVech {
public:
  // m: task size; scale: t (m, all > 0); weight: w (m x m, symmetric, >= 0).
  // Throws std::invalid_argument on bad sizes or values.
  TaskVech(int m, const Eigen::VectorXd& scale, const Eigen::MatrixXd& weight);
  // Unscaled, unweighted task of size m.
  explicit TaskVech(int m);

  int m() const { return m_; }
  int rows() const { return static_cast<int>(row_a_.size()); }  // m(m+1)/2
  const Eigen::VectorXd& scale() const { return scale_; }
  // w_aa, the weight of axis a's own entry (0: the axis is "don't care").
  double axis_weight(int a) const { return axis_weight_[a]; }

  // Cv (rows x na) from the lifted task Jacobian J_{|S} (m x na). Cv must be sized.
  void build_rows(const Eigen::Ref<const Eigen::MatrixXd>& lifted_jacobian, Eigen::Ref<Eigen::MatrixXd> cv) const noexcept;
  // v = vech_w(T g T) for a symmetric (or symmetrised here) m x m matrix g. v must be sized.
  void build_target(const Eigen::MatrixXd& g, Eigen::VectorXd& v) const noexcept;
  // The symmetric m x m matrix R such that r^T vech_w(X) = tr(R X) for every symmetric X
  // (r: rows entries, e.g. a residual): R_aa = w_aa r_aa, R_ab = R_ba = w_ab r_ab / 2 with
  // w the row's factor. It turns second derivatives of gamma into those of r^T r / 2.
  void dual_matrix(const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::MatrixXd& R) const noexcept;

private:
  int m_;
  Eigen::VectorXd scale_, axis_weight_;
  std::vector<int> row_a_, row_b_;
  std::vector<double> row_weight_;  // sqrt(w_ab) (sqrt 2 off the diagonal) t_a t_b
};

// Plain vech (upper triangle, column by column) of a symmetric matrix, and back.
Eigen::VectorXd vech(const Eigen::MatrixXd& symmetric);
Eigen::MatrixXd unvech(const Eigen::VectorXd& v, int m);  // throws std::invalid_argument on a bad size
// m such that m(m+1)/2 == n, or -1.
int task_size_of_vech(Eigen::Index n);
// t = (1, 1, 1, L, L, L): the 6-D task scaling of sec. 7.
Eigen::VectorXd six_d_scaling(double length);

}  // namespace sotvsa::compliance
