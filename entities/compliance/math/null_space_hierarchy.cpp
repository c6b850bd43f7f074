#include "compliance/math/null_space_hierarchy.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sotvsa::compliance {

NullSpaceHierarchy::NullSpaceHierarchy(int na, const std::vector<int>& level_rows, double rank_tolerance)
    : na_(na), rank_tolerance_(rank_tolerance) {
  if (na < 1) throw std::invalid_argument("the hierarchy needs na >= 1 unknowns, got " + std::to_string(na));
  if (!(rank_tolerance > 0 && rank_tolerance < 1))
    throw std::invalid_argument("rank tolerance must be in (0, 1), got " + std::to_string(rank_tolerance));
  identity_.setIdentity(na, na);
  row_space_.setZero(na, na);
  // Each level is built in place (reserve, then emplace: never moved), its eigen solver
  // constructed at its size: a size-constructed SelfAdjointEigenSolver leaves its
  // ComputationInfo unset until compute(), so assigning or moving one reads an
  // indeterminate enum, which is undefined behaviour.
  levels_.reserve(level_rows.size());
  for (std::size_t k = 0; k < level_rows.size(); ++k) {
    const int r = level_rows[k];
    if (r < 1) throw std::invalid_argument("level " + std::to_string(k) + " has " + std::to_string(r) + " rows");
    Level& l = levels_.emplace_back(r);
    l.rows = r;
    l.gram.setZero(r, r);
    l.X_of_freedom.resize(static_cast<std::size_t>(na) + 1);  // [0] unused: no freedom, no SVD
    l.svd_of_freedom.resize(static_cast<std::size_t>(na) + 1);
    for (int n = 1; n <= na; ++n) {
      l.X_of_freedom[static_cast<std::size_t>(n)].setZero(r, n);
      l.svd_of_freedom[static_cast<std::size_t>(n)] =
          Eigen::JacobiSVD<Eigen::MatrixXd>(r, n, Eigen::ComputeThinU | Eigen::ComputeFullV);
    }
    l.Z_store.setZero(na, na);
    l.residual.setZero(r);
    l.w.setZero(std::min(r, na));
    l.y.setZero(na);
  }
}

void NullSpaceHierarchy::analyse(const std::vector<Eigen::MatrixXd>& Cv) noexcept {
  int used = 0;
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    Level& l = levels_[k];
    const Eigen::Ref<const Eigen::MatrixXd> Zp = basis_before(k);
    const Eigen::Index n = Zp.cols();
    l.n = n;
    l.gram.noalias() = Cv[k] * Cv[k].transpose();
    l.gram_eigen.compute(l.gram, Eigen::EigenvaluesOnly);
    l.norm = std::sqrt(std::max(0.0, l.gram_eigen.eigenvalues()[l.rows - 1]));
    l.threshold = rank_tolerance_ * l.norm;
    if (n == 0) {
      l.rank = 0;
      l.free = 0;
      l.row_space_end = used;
      continue;
    }
    Eigen::MatrixXd& X = l.X_of_freedom[static_cast<std::size_t>(n)];
    X.noalias() = Cv[k] * Zp;
    auto& svd = l.svd_of_freedom[static_cast<std::size_t>(n)];
    svd.compute(X, Eigen::ComputeThinU | Eigen::ComputeFullV);
    const auto& s = svd.singularValues();
    int rank = 0;
    while (rank < s.size() && s[rank] > l.threshold) ++rank;
    l.rank = rank;
    l.free = n - rank;
    l.Z_store.leftCols(l.free).noalias() = Zp * svd.matrixV().rightCols(l.free);
    if (rank > 0) row_space_.middleCols(used, rank).noalias() = Zp * svd.matrixV().leftCols(rank);
    used += rank;
    l.row_space_end = used;
  }
}

void NullSpaceHierarchy::solve(const std::vector<Eigen::MatrixXd>& Cv, const std::vector<Eigen::VectorXd>& v,
                               const Eigen::VectorXd& Gamma0, double damping, Eigen::VectorXd& Gamma) noexcept {
  Gamma = Gamma0;
  const double lambda2 = damping * damping;
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    Level& l = levels_[k];
    if (l.rank == 0) continue;
    const Eigen::Ref<const Eigen::MatrixXd> Zp = basis_before(k);
    l.residual = v[k];
    l.residual.noalias() -= Cv[k] * Gamma;
    const auto& svd = l.svd();
    const auto& s = svd.singularValues();
    auto w = l.w.head(l.rank);
    w.noalias() = svd.matrixU().leftCols(l.rank).transpose() * l.residual;
    for (int i = 0; i < l.rank; ++i) w[i] *= s[i] / (s[i] * s[i] + lambda2);  // = 1/s without damping
    auto y = l.y.head(l.n);
    y.noalias() = svd.matrixV().leftCols(l.rank) * w;
    Gamma.noalias() += Zp * y;
  }
}

}  // namespace sotvsa::compliance
