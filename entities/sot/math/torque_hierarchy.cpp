#include "sot/math/torque_hierarchy.hpp"

#include "sot/math/jacobi_svd.hpp"

#include <Eigen/Householder>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace sotvsa::sot {

TorqueHierarchy::TorqueHierarchy(int na, const std::vector<int>& task_sizes, HierarchySettings settings)
    : na_(na), settings_(settings), llt_(na > 0 ? na : 0) {
  if (na < 1) throw std::invalid_argument("TorqueHierarchy: na (torques) must be >= 1, got " + std::to_string(na));
  if (!(settings.rank_threshold >= 0) || !(settings.metric_rank_threshold >= 0))
    throw std::invalid_argument("TorqueHierarchy: rank thresholds must be >= 0");
  int m_max = 1;
  for (std::size_t i = 0; i < task_sizes.size(); ++i) {
    const int m = task_sizes[i];
    if (m < 1)
      throw std::invalid_argument("TorqueHierarchy: task " + std::to_string(i) + " must have >= 1 row, got " +
                                  std::to_string(m));
    m_max = std::max(m_max, m);
    TaskLevel level;
    level.G.setZero(m, na);
    level.mu.setZero(m);
    level.ddx_ref.setZero(m);
    level.ddx.setZero(m);
    levels_.push_back(std::move(level));
  }
  W_.setIdentity(na, na);
  T_.setIdentity(na, na);
  Z_.setZero(na, na);
  Znext_.setZero(na, na);
  GT_.setZero(m_max, na);
  XV_.setZero(m_max, na);
  V_.setZero(na, na);
  Vnull_.setZero(na, na);
  sigma_.setZero(na);
  r_.setZero(m_max);
  y_.setZero(na);
  t_.setZero(na);
  tau_.setZero(na);
  Zy_.setZero(na);
  XT_.setZero(na, m_max);
  Vm_.setZero(m_max, m_max);
  range_.setZero(na, m_max);
  householder_tau_.setZero(m_max);
  work_.setZero(std::max(na, m_max));  // Householder workspace: rows or columns of what it reflects
  phi_eig_.resize(na);
}

// tau = T t with t unweighted: T = I (Moore-Penrose), L^-T (W = L L'), V_r S_r^-1/2 (Phi).
bool TorqueHierarchy::change_of_variables() {
  switch (settings_.metric) {
    case Metric::moore_penrose:
      nt_ = na_;
      T_.setIdentity();
      return true;
    case Metric::weighted:
      llt_.compute(W_);
      if (llt_.info() != Eigen::Success) return false;
      nt_ = na_;
      T_.setIdentity();
      llt_.matrixU().solveInPlace(T_);  // U = L', so T = L^-T
      return true;
    case Metric::support_consistent: {
      if (!phi_eig_.compute(W_)) return false;
      const auto& s = phi_eig_.eigenvalues();  // ascending
      const double smax = s(na_ - 1);
      if (!(smax > 0)) return false;
      nt_ = 0;
      for (int k = 0; k < na_; ++k) {
        if (!(s(k) > settings_.metric_rank_threshold * smax)) continue;
        T_.col(nt_++) = phi_eig_.eigenvectors().col(k) / std::sqrt(s(k));
      }
      return true;
    }
  }
  return false;
}

double TorqueHierarchy::damping_squared(TaskLevel& level, const Eigen::Ref<const Eigen::VectorXd>& sigma,
                                        double threshold) {
  double l2 = level.damping * level.damping;
  if (level.damping_threshold > 0 && level.damping_max > 0) {
    double smin = std::numeric_limits<double>::infinity();
    for (Eigen::Index k = 0; k < sigma.size(); ++k)
      if (sigma(k) > threshold) smin = std::min(smin, sigma(k));
    if (smin < level.damping_threshold) {
      const double ratio = smin / level.damping_threshold;
      l2 += (1.0 - ratio * ratio) * level.damping_max * level.damping_max;
    }
  }
  level.applied_damping = std::sqrt(l2);
  return l2;
}

// X = G_i T Z with at least as many rows as columns: Jacobi on X itself, its n_z right
// singular vectors are V; the null columns of V map Z to the next basis.
int TorqueHierarchy::solve_tall(TaskLevel& level, double threshold, Eigen::Index m) {
  auto Z = Z_.topLeftCorner(nt_, nz_);
  auto XV = XV_.topLeftCorner(m, nz_);
  auto V = V_.topLeftCorner(nz_, nz_);
  auto sigma = sigma_.head(nz_);
  const auto r = r_.head(m);
  XV.noalias() = GT_.topLeftCorner(m, nt_) * Z;
  one_sided_jacobi_svd(XV, V, sigma);
  // y = sum over the kept directions v_k s_k/(s_k^2 + l^2) u_k' r, with XV.col(k) = u_k s_k.
  auto y = y_.head(nz_);
  y.setZero();
  const double l2 = damping_squared(level, sigma, threshold);
  int nnull = 0;
  for (int k = 0; k < nz_; ++k) {
    if (sigma(k) > threshold) {
      ++level.rank;
      y += (XV.col(k).dot(r) / (sigma(k) * sigma(k) + l2)) * V.col(k);
    } else {
      Vnull_.col(nnull++).head(nz_) = V.col(k);
    }
  }
  if (nnull > 0) Znext_.topLeftCorner(nt_, nnull).noalias() = Z * Vnull_.topLeftCorner(nz_, nnull);
  return nnull;
}

// X = G_i T Z wider than tall (a small task with much freedom left, the usual case): Jacobi
// on X^T (n_z x m) needs m(m-1)/2 rotations per sweep instead of n_z(n_z-1)/2. X^T Vm =
// [w_1 .. w_m] with |w_k| = s_k gives X = Vm diag(s) (w/s)^T: the right singular vectors
// are w_k / s_k. The next basis is Z times the orthogonal complement of the kept ones,
// from their Householder QR (Z Q, dropping the first columns: no n_z x n_z matrix).
int TorqueHierarchy::solve_wide(TaskLevel& level, double threshold, Eigen::Index m) {
  auto Z = Z_.topLeftCorner(nt_, nz_);
  auto XT = XT_.topLeftCorner(nz_, m);
  auto Vm = Vm_.topLeftCorner(m, m);
  auto sigma = sigma_.head(m);
  const auto r = r_.head(m);
  XT.noalias() = Z.transpose() * GT_.topLeftCorner(m, nt_).transpose();
  one_sided_jacobi_svd(XT, Vm, sigma);
  auto y = y_.head(nz_);
  y.setZero();
  const double l2 = damping_squared(level, sigma, threshold);
  int rank = 0;
  for (int k = 0; k < m; ++k) {
    if (!(sigma(k) > threshold)) continue;
    // v_k s_k/(s_k^2 + l^2) u_k' r with v_k = w_k / s_k and u_k = Vm.col(k)
    y += (Vm.col(k).dot(r) / (sigma(k) * sigma(k) + l2)) * XT.col(k);
    range_.col(rank++).head(nz_) = XT.col(k) / sigma(k);
  }
  level.rank = rank;
  auto next = Znext_.topLeftCorner(nt_, nz_);
  next = Z;
  for (int j = 0; j < rank; ++j) {
    auto column = range_.col(j).segment(j, nz_ - j);
    double tau = 0, beta = 0;
    column.makeHouseholderInPlace(tau, beta);
    const auto essential = range_.col(j).segment(j + 1, nz_ - j - 1);
    if (j + 1 < rank)
      range_.block(j, j + 1, nz_ - j, rank - j - 1).applyHouseholderOnTheLeft(essential, tau, work_.data());
    next.rightCols(nz_ - j).applyHouseholderOnTheRight(essential, tau, work_.data());
  }
  // Z Q = [Z Q_range, Z Q_null]: keep the last n_z - rank columns, moved to the front
  // (ascending, so a column is read before it is overwritten).
  const int nnull = static_cast<int>(nz_) - rank;
  for (int c = 0; c < nnull; ++c) next.col(c) = next.col(c + rank);
  return nnull;
}

bool TorqueHierarchy::solve() {
  tau_.setZero();
  // A non-finite level would not show in tau: a NaN in G makes its rank threshold NaN,
  // so the level counts as rank 0 and gives its freedom to the levels below, and a level
  // past the last freedom only reports. Refuse the solve instead.
  for (const auto& level : levels_) {
    if (!level.G.allFinite() || !level.mu.allFinite() || !level.ddx_ref.allFinite()) return false;
  }
  const bool metric_ok = change_of_variables();
  if (!metric_ok) {
    for (auto& level : levels_) {
      level.rank = 0;
      level.ddx = level.mu;
      level.residual_norm = (level.ddx_ref - level.mu).norm();
    }
    return false;
  }
  const auto T = T_.leftCols(nt_);
  nz_ = nt_;
  Z_.topLeftCorner(nt_, nt_).setIdentity();
  for (auto& level : levels_) {
    const auto m = level.G.rows();
    level.rank = 0;
    level.applied_damping = 0;
    if (nz_ == 0) continue;  // no freedom left: the level only reports its residual
    auto GT = GT_.topLeftCorner(m, nt_);
    GT.noalias() = level.G * T;
    const double threshold = settings_.rank_threshold * GT.norm();
    auto r = r_.head(m);
    r = level.ddx_ref - level.mu;
    r.noalias() -= level.G * tau_;
    const int nnull = m < nz_ ? solve_wide(level, threshold, m) : solve_tall(level, threshold, m);
    auto Zy = Zy_.head(nt_);
    Zy.noalias() = Z_.topLeftCorner(nt_, nz_) * y_.head(nz_);
    tau_.noalias() += T * Zy;
    Z_.swap(Znext_);  // same-size buffers: swaps pointers, allocates nothing
    nz_ = nnull;
  }
  const bool finite = tau_.allFinite();
  if (!finite) tau_.setZero();
  for (auto& level : levels_) {
    level.ddx = level.mu;
    level.ddx.noalias() += level.G * tau_;
    level.residual_norm = (level.ddx_ref - level.ddx).norm();
  }
  return finite;
}

}  // namespace sotvsa::sot
