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
  levels_.resize(level_rows.size());
  for (std::size_t k = 0; k < level_rows.size(); ++k) {
    const int r = level_rows[k];
    if (r < 1) throw std::invalid_argument("level " + std::to_string(k) + " has " + std::to_string(r) + " rows");
    Level& l = levels_[k];
    l.rows = r;
    l.gram.setZero(r, r);
    l.gram_eigen = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(r);
    // Sized for a level that sees all the freedom; resized if the higher levels take some.
    l.X.setZero(r, na);
    l.svd = Eigen::JacobiSVD<Eigen::MatrixXd>(r, na, Eigen::ComputeThinU | Eigen::ComputeFullV);
    l.Z.setZero(na, na);
    l.residual.setZero(r);
    l.w.setZero(std::min(r, na));
    l.y.setZero(na);
  }
}

void NullSpaceHierarchy::analyse(const std::vector<Eigen::MatrixXd>& Cv) noexcept {
  int used = 0;
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    Level& l = levels_[k];
    const Eigen::MatrixXd& Zp = basis_before(k);
    const Eigen::Index n = Zp.cols();
    l.gram.noalias() = Cv[k] * Cv[k].transpose();
    l.gram_eigen.compute(l.gram, Eigen::EigenvaluesOnly);
    l.norm = std::sqrt(std::max(0.0, l.gram_eigen.eigenvalues()[l.rows - 1]));
    l.threshold = rank_tolerance_ * l.norm;
    if (n == 0) {
      l.rank = 0;
      if (l.Z.cols() != 0) l.Z.resize(na_, 0);
      l.row_space_end = used;
      continue;
    }
    if (l.X.cols() != n) {  // the freedom changed: resize this level once
      l.X.resize(l.rows, n);
      l.svd = Eigen::JacobiSVD<Eigen::MatrixXd>(l.rows, n, Eigen::ComputeThinU | Eigen::ComputeFullV);
      l.w.resize(std::min<Eigen::Index>(l.rows, n));
      l.y.resize(n);
    }
    l.X.noalias() = Cv[k] * Zp;
    l.svd.compute(l.X, Eigen::ComputeThinU | Eigen::ComputeFullV);
    const auto& s = l.svd.singularValues();
    int rank = 0;
    while (rank < s.size() && s[rank] > l.threshold) ++rank;
    l.rank = rank;
    const Eigen::Index free = n - rank;
    if (l.Z.cols() != free) l.Z.resize(na_, free);
    l.Z.noalias() = Zp * l.svd.matrixV().rightCols(free);
    if (rank > 0) row_space_.middleCols(used, rank).noalias() = Zp * l.svd.matrixV().leftCols(rank);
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
    const Eigen::MatrixXd& Zp = basis_before(k);
    l.residual = v[k];
    l.residual.noalias() -= Cv[k] * Gamma;
    const auto& s = l.svd.singularValues();
    auto w = l.w.head(l.rank);
    w.noalias() = l.svd.matrixU().leftCols(l.rank).transpose() * l.residual;
    for (int i = 0; i < l.rank; ++i) w[i] *= s[i] / (s[i] * s[i] + lambda2);  // = 1/s without damping
    l.y.noalias() = l.svd.matrixV().leftCols(l.rank) * w;
    Gamma.noalias() += Zp * l.y;
  }
}

}  // namespace sotvsa::compliance
