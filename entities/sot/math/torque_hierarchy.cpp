#include "sot/math/torque_hierarchy.hpp"

#include "sot/math/jacobi_svd.hpp"

#include <algorithm>
#include <cmath>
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
  PV_.setZero(na, na);
  Pphi_.setZero(na, na);
  psigma_.setZero(na);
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
      Pphi_ = W_;
      one_sided_jacobi_svd(Pphi_, PV_, psigma_);  // Phi V = V diag(s): s the eigenvalues
      const double smax = psigma_.maxCoeff();
      if (!(smax > 0)) return false;
      nt_ = 0;
      for (int k = 0; k < na_; ++k) {
        if (!(psigma_(k) > settings_.metric_rank_threshold * smax)) continue;
        T_.col(nt_++) = PV_.col(k) / std::sqrt(psigma_(k));
      }
      return true;
    }
  }
  return false;
}

bool TorqueHierarchy::solve() {
  tau_.setZero();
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
    if (nz_ == 0) continue;  // no freedom left: the level only reports its residual
    auto GT = GT_.topLeftCorner(m, nt_);
    GT.noalias() = level.G * T;
    const double threshold = settings_.rank_threshold * GT.norm();
    auto Z = Z_.topLeftCorner(nt_, nz_);
    auto r = r_.head(m);
    r = level.ddx_ref - level.mu;
    r.noalias() -= level.G * tau_;
    auto XV = XV_.topLeftCorner(m, nz_);
    auto V = V_.topLeftCorner(nz_, nz_);
    auto sigma = sigma_.head(nz_);
    XV.noalias() = GT * Z;
    one_sided_jacobi_svd(XV, V, sigma);
    // y = sum over the kept directions v_k s_k/(s_k^2 + l^2) u_k' r, with XV.col(k) = u_k s_k.
    auto y = y_.head(nz_);
    y.setZero();
    const double l2 = level.damping * level.damping;
    int nnull = 0;
    for (int k = 0; k < nz_; ++k) {
      if (sigma(k) > threshold) {
        ++level.rank;
        y += (XV.col(k).dot(r) / (sigma(k) * sigma(k) + l2)) * V.col(k);
      } else {
        Vnull_.col(nnull++).head(nz_) = V.col(k);
      }
    }
    auto Zy = Zy_.head(nt_);
    Zy.noalias() = Z * y;
    tau_.noalias() += T * Zy;
    if (nnull > 0) Znext_.topLeftCorner(nt_, nnull).noalias() = Z * Vnull_.topLeftCorner(nz_, nnull);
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
