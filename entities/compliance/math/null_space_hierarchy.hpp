// Strict hierarchy of compliance least squares in the null-space-basis form (compliance.md
// sec. 4, the recommended implementation), without bounds.
//
// What it is for: levels k = 1..p, each min ||Cv_k Gamma - v_k|| (task_vech.hpp), level k
// only in the freedom the higher levels left. The result is the lexicographic optimum,
// the closest to the start Gamma_0 (0, or a nominal compliance) in the 2-norm.
//
// The one idea: keep an orthonormal basis Z_{k-1} of what is still free instead of a
// projector, and solve each level in its coordinates:
//     X = Cv_k Z_{k-1};  y = X^{+,lambda} (v_k - Cv_k Gamma);  Gamma += Z_{k-1} y;
//     Z_k = Z_{k-1} null(X)
// The null space comes from the UNdamped SVD of X, with the ABSOLUTE rank threshold
// 1e-8 ||Cv_k||_2 (relative to the unprojected level): a threshold relative to X would
// invert rounding noise once the higher levels have used the freedom up (the doc's first
// attempt blew up to 1e17). Damping acts on y only, so a damped level never leaks into
// the levels above it (Z-form leak 1e-12 against 7e-2 for a damped projector).
//
// The same pass yields an orthonormal basis of the row space of the stacked levels
// [Cv_1; ...; Cv_k] (the columns Z_{k-1} V_range): the equality rows E that the bounded
// cascade keeps fixed (bounded_cascade.hpp).
//
// Model/Data: sizes fixed at construction, which allocates everything: analyse() and
// solve() allocate nothing, even when a level's rank changes between calls (a singular
// posture, a higher level losing rank). The freedom n a level sees can be anything from 1
// to na, so each level keeps one SVD per n, sized at construction (for na = 30 and a 6-D
// task, ~300 KB per level), and its bases live in na x na storage
// (tests/compliance/test_compliance_allocation.cpp).
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <vector>

namespace sotvsa::compliance {

class NullSpaceHierarchy {
public:
  // na unknowns; level_rows[k] = rows of Cv_k. Throws std::invalid_argument.
  NullSpaceHierarchy(int na, const std::vector<int>& level_rows, double rank_tolerance = 1e-8);

  int na() const { return na_; }
  int levels() const { return static_cast<int>(levels_.size()); }

  // The SVDs, ranks, null-space and row-space bases of the levels (Cv[k]: rows_k x na).
  void analyse(const std::vector<Eigen::MatrixXd>& Cv) noexcept;
  // After analyse(): Gamma = Gamma0 + the hierarchy's steps; damping lambda (>= 0) on
  // every level's step (units of Cv's singular values).
  void solve(const std::vector<Eigen::MatrixXd>& Cv, const std::vector<Eigen::VectorXd>& v,
             const Eigen::VectorXd& Gamma0, double damping, Eigen::VectorXd& Gamma) noexcept;

  // ||Cv_k||_2, the scale of level k's rank threshold.
  double level_norm(int k) const { return levels_[static_cast<std::size_t>(k)].norm; }
  int rank(int k) const { return levels_[static_cast<std::size_t>(k)].rank; }
  // Free dimension left after level k (na - sum of the ranks up to k).
  int freedom_after(int k) const { return static_cast<int>(levels_[static_cast<std::size_t>(k)].free); }
  // Orthonormal basis of what is free after level k (na x freedom_after(k)).
  Eigen::Ref<const Eigen::MatrixXd> null_basis(int k) const {
    const Level& l = levels_[static_cast<std::size_t>(k)];
    return l.Z_store.leftCols(l.free);
  }
  // Orthonormal basis (columns) of the row space of [Cv_1; ...; Cv_k]: the first
  // row_space_end(k) columns of row_space().
  const Eigen::MatrixXd& row_space() const { return row_space_; }
  int row_space_end(int k) const { return levels_[static_cast<std::size_t>(k)].row_space_end; }

private:
  struct Level {
    explicit Level(int rows) : gram_eigen(rows) {}
    // ||Cv_k||_2 = sqrt(lambda_max(Cv_k Cv_k^T)): the largest eigenvalue is accurate to
    // rounding even though the small ones of the Gram matrix are not (only it is used)
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> gram_eigen;
    Eigen::MatrixXd gram;
    // X_of_freedom[n] = Cv_k Z_{k-1} when Z_{k-1} has n columns, and svd_of_freedom[n]
    // its SVD (JacobiSVD::compute takes a plain matrix: a block would be copied).
    std::vector<Eigen::MatrixXd> X_of_freedom;
    std::vector<Eigen::JacobiSVD<Eigen::MatrixXd>> svd_of_freedom;
    Eigen::MatrixXd Z_store;                     // Z_k = Z_store.leftCols(free)
    Eigen::VectorXd residual, w, y;
    int rows = 0, rank = 0, row_space_end = 0;
    Eigen::Index n = 0, free = 0;                // the freedom seen, and left
    double norm = 0, threshold = 0;
    const Eigen::JacobiSVD<Eigen::MatrixXd>& svd() const { return svd_of_freedom[static_cast<std::size_t>(n)]; }
  };
  // The freedom level k works in: all of it for the first level.
  Eigen::Ref<const Eigen::MatrixXd> basis_before(std::size_t k) const {
    if (k == 0) return identity_;
    const Level& l = levels_[k - 1];
    return l.Z_store.leftCols(l.free);
  }

  int na_;
  double rank_tolerance_;
  std::vector<Level> levels_;
  Eigen::MatrixXd identity_, row_space_;
};

}  // namespace sotvsa::compliance
