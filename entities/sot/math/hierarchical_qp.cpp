#include "sot/math/hierarchical_qp.hpp"

#include <Eigen/Householder>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace sotvsa::sot {

const char* to_string(HqpStatus s) {
  switch (s) {
    case HqpStatus::optimal: return "optimal";
    case HqpStatus::infeasible: return "infeasible hard level";
    case HqpStatus::iteration_limit: return "iteration limit";
    case HqpStatus::invalid_input: return "invalid input";
    case HqpStatus::numerical_failure: return "numerical failure";
  }
  return "?";
}

HqpProblem::HqpProblem(int n, const std::vector<int>& level_rows) : n_(n) {
  if (n < 1) throw std::invalid_argument("HqpProblem: n (unknowns) must be >= 1, got " + std::to_string(n));
  if (level_rows.empty()) throw std::invalid_argument("HqpProblem: at least one level is needed");
  const double inf = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < level_rows.size(); ++k) {
    const int m = level_rows[k];
    if (m < 1)
      throw std::invalid_argument("HqpProblem: level " + std::to_string(k) + " must have >= 1 row, got " +
                                  std::to_string(m));
    HqpLevel level;
    level.A.setZero(m, n);
    level.lower.setConstant(m, -inf);
    level.upper.setConstant(m, inf);
    levels_.push_back(std::move(level));
    total_rows_ += m;
  }
}

HqpWorkspace::HqpWorkspace(const HqpProblem& problem, HqpSettings s)
    : settings(s), n_(problem.variables()), rows_(problem.total_rows()) {
  int m_max = 1;
  offset_.push_back(0);
  for (int k = 0; k < problem.levels(); ++k) {
    m_max = std::max(m_max, problem.rows(k));
    for (int i = 0; i < problem.rows(k); ++i) level_of_.push_back(k);
    offset_.push_back(offset_.back() + problem.rows(k));
  }
  const auto rows = static_cast<std::size_t>(rows_);
  x.setZero(n_);
  x_last_good.setZero(n_);
  cold_start.setZero(n_);
  violation.setZero(problem.levels());
  level_iterations.setZero(problem.levels());
  active_set.assign(rows, HqpRowState::free);
  role_.assign(rows, Role::pending);
  state_.assign(rows, HqpRowState::free);
  in_hard_.assign(rows, 0);
  mask_.assign(rows, 0);
  prev_mask_.assign(rows, 0);
  side_.assign(rows, HqpRowState::free);
  prev_side_.assign(rows, HqpRowState::free);
  own_.assign(rows, HqpRowState::free);
  prev_own_.assign(rows, HqpRowState::free);
  dependent_.assign(rows, 0);
  scratch_.assign(rows, 0);
  scratch_side_.assign(rows, HqpRowState::free);
  scratch2_.assign(rows, 0);
  scratch2_side_.assign(rows, HqpRowState::free);
  cand_.assign(static_cast<std::size_t>(n_), 0);
  lo_.setZero(rows_);
  up_.setZero(rows_);
  row_norm_.setZero(rows_);
  value_.setZero(rows_);
  slope_.setZero(rows_);
  hard_.assign(static_cast<std::size_t>(n_), 0);
  hard_side_.assign(static_cast<std::size_t>(n_), HqpRowState::free);
  QR_.setZero(n_, n_);
  hc_.setZero(n_);
  obj_.assign(static_cast<std::size_t>(m_max), 0);
  M_.setZero(m_max, n_);
  AZT_.setZero(n_, rows_);
  az_serial_.assign(rows, 0);
  level_bounds_.assign(static_cast<std::size_t>(problem.levels()), 0);
  Zf_.setIdentity(n_, n_);
  Z2_.setZero(n_, n_);
  N_.setZero(n_, n_);
  pz_.setZero(n_);
  T_.setZero(n_, m_max);
  K_.setZero(m_max, m_max);
  target_.setZero(m_max);
  r_.setZero(m_max);
  hc2_.setZero(m_max);
  hc3_.setZero(m_max);
  colnorm_.setZero(m_max);
  s_.setZero(m_max);
  perm_.assign(static_cast<std::size_t>(m_max), 0);
  p_.setZero(n_);
  g_.setZero(n_);
  nu_.setZero(n_);
  v_.setZero(n_);
  work_.setZero(std::max(n_, m_max));
  slack_.setZero(m_max);
}

int HqpWorkspace::active_rows() const {
  return static_cast<int>(std::count_if(active_set.begin(), active_set.end(),
                                        [](HqpRowState s) { return s != HqpRowState::free; }));
}

int HqpWorkspace::active_inequalities(const HqpProblem& problem) const {
  int count = 0;
  for (int k = 0; k < problem.levels(); ++k)
    for (int i = 0; i < problem.rows(k); ++i)
      count += (problem.level(k).lower(i) < problem.level(k).upper(i) && state(k, i) != HqpRowState::free) ? 1 : 0;
  return count;
}

void HqpWorkspace::reset() {
  std::fill(active_set.begin(), active_set.end(), HqpRowState::free);
  x.setZero();
  have_previous_ = false;
}

// The reflector H = I - tau v v', v = [1; essential], applied to every column of X (rows:
// 1 + essential.size()), one column at a time: its dot and its update while the column is in
// L1, in one pass, where Eigen's applyHouseholderOnTheLeft makes two (a generic
// matrix-vector product, then a rank-1 update) through kernels sized at run time. The same
// arithmetic but for the order of the sums (docs/hqp.md sec. 6.20).
template <typename Target, typename Essential>
void reflect_columns(Target&& X, const Essential& essential, double tau) {
  if (tau == 0.0) return;
  const Eigen::Index m = essential.size();
  for (Eigen::Index c = 0; c < X.cols(); ++c) {
    auto col = X.col(c);
    const double s = tau * (col(0) + essential.dot(col.tail(m)));
    col(0) -= s;
    col.tail(m) -= s * essential;
  }
}

// Step k of a Householder QR of A in place: A's column k from row k on becomes reflector
// k (beta on the diagonal, its essential part below it), applied then to the columns
// after k. Returns its tau (H = I - tau v v').
template <typename Matrix>
double householder_step(Matrix&& A, Eigen::Index k) {
  const Eigen::Index rows = A.rows(), cols = A.cols();
  double tau = 0, beta = 0;
  A.col(k).tail(rows - k).makeHouseholderInPlace(tau, beta);
  A(k, k) = beta;
  if (k + 1 < cols) reflect_columns(A.block(k, k + 1, rows - k, cols - k - 1), A.col(k).tail(rows - k - 1), tau);
  return tau;
}

// The solver: one object per solve over the workspace's buffers (no state of its own).
struct HqpSolver {
  using Role = HqpWorkspace::Role;
  const HqpProblem& P;
  HqpWorkspace& W;
  const int n;
  const double feas, dual;
  int level = 0;          // the level being solved
  int n_obj = 0;          // objective rows of this level
  double rank_thr = 0.0;  // absolute pivot threshold of this level
  int nr = 0;             // reduced dimension: columns of Z (the freedom the frozen rows leave)
  bool z_identity = true; // nothing frozen yet: Z = I, no products

  bool warm = false;
  // M_ holds the objective rows times H_0 ... H_{mq_nh - 1} (the hard working set's
  // reflectors) when mq_valid: a step that only appended a bound or an objective row
  // updates it instead of reflecting every row by every reflector again.
  bool mq_valid = false;
  int mq_nh = 0;
  const bool reuse;  // settings.reuse_factorisations

  HqpSolver(const HqpProblem& p, HqpWorkspace& w)
      : P(p), W(w), n(p.variables()), feas(w.settings.feasibility_tolerance), dual(w.settings.dual_tolerance), nr(n),
        reuse(w.settings.reuse_factorisations) {}

  auto Z() { return W.Zf_.leftCols(nr); }

  auto row(int r) const {
    const int k = W.level_of_[static_cast<std::size_t>(r)];
    return P.level(k).A.row(r - W.offset_[static_cast<std::size_t>(k)]);
  }
  // Z' a_r in the current reduced coordinates, computed once per basis Z (docs/hqp.md sec. 3).
  auto projected(int r) {
    auto out = W.AZT_.col(r).head(nr);
    std::uint64_t& stamp = W.az_serial_[static_cast<std::size_t>(r)];
    if (stamp != W.z_serial_ || !reuse) {
      if (z_identity)
        out = row(r).transpose();
      else
        out.noalias() = Z().transpose() * row(r).transpose();
      stamp = W.z_serial_;
    }
    return out;
  }
  // A new basis Z: every kept projection is stale.
  void basis_changed() { ++W.z_serial_; }
  double raw_lower(int r) const {
    const int k = W.level_of_[static_cast<std::size_t>(r)];
    return P.level(k).lower(r - W.offset_[static_cast<std::size_t>(k)]);
  }
  double raw_upper(int r) const {
    const int k = W.level_of_[static_cast<std::size_t>(r)];
    return P.level(k).upper(r - W.offset_[static_cast<std::size_t>(k)]);
  }
  std::int8_t& in_hard(int r) { return W.in_hard_[static_cast<std::size_t>(r)]; }
  Role& role(int r) { return W.role_[static_cast<std::size_t>(r)]; }
  HqpRowState& state(int r) { return W.state_[static_cast<std::size_t>(r)]; }

  // --- the hard working set: Householder QR of the transposed rows, column by column ---

  // Reflects column j of QR_ by the reflectors 0..j-1 and makes reflector j from it.
  // Returns false (nothing stored) if the row is dependent on the columns before it.
  // The hard rows are factored in the reduced coordinates: column = Z' a_r (n_r).
  auto essential(int i) { return W.QR_.col(i).head(nr).tail(nr - i - 1); }
  bool factor_column(int j, int r) {
    auto col = W.QR_.col(j).head(nr);
    col = projected(r);
    for (int i = 0; i < j; ++i)
      reflect_columns(col.tail(nr - i), essential(i), W.hc_(i));
    if (!(col.tail(nr - j).norm() > W.settings.rank_threshold * std::max(W.row_norm_(r), 1e-300))) return false;
    W.hc_(j) = householder_step(W.QR_.topLeftCorner(nr, j + 1), j);
    return true;
  }
  bool append_hard(int r, HqpRowState side) {
    if (W.n_hard_ >= nr || !factor_column(W.n_hard_, r)) return false;
    W.hard_[static_cast<std::size_t>(W.n_hard_)] = r;
    W.hard_side_[static_cast<std::size_t>(W.n_hard_)] = side;
    ++W.n_hard_;
    in_hard(r) = 1;
    state(r) = side;
    return true;
  }
  // Appends rows[0..m) (sides[]) at once: the existing reflectors applied to all of them as
  // one block, then each factored in turn, the dependent ones skipped (a skipped row's
  // state becomes free unless it is frozen). Returns how many entered.
  int append_batch(const int* rows, const HqpRowState* sides, int m) {
    mq_valid = false;
    const int j0 = W.n_hard_;
    const int mm = std::min(m, nr - j0);
    if (mm <= 0) {
      for (int c = 0; c < m; ++c)
        if (role(rows[c]) != Role::frozen) state(rows[c]) = HqpRowState::free;
      return 0;
    }
    for (int c = 0; c < mm; ++c) {
      W.QR_.col(j0 + c).head(nr) = projected(rows[c]);
      W.cand_[static_cast<std::size_t>(j0 + c)] = c;
    }
    for (int i = 0; i < j0; ++i)
      reflect_columns(W.QR_.block(i, j0, nr - i, mm), essential(i), W.hc_(i));
    int j = j0, end = j0 + mm;
    while (j < end) {
      const int c = W.cand_[static_cast<std::size_t>(j)], r = rows[c];
      auto col = W.QR_.col(j).head(nr);
      if (!(col.tail(nr - j).norm() > W.settings.rank_threshold * std::max(W.row_norm_(r), 1e-300))) {
        if (role(r) != Role::frozen) state(r) = HqpRowState::free;
        --end;  // the last candidate takes its place
        if (end > j) {
          W.QR_.col(j) = W.QR_.col(end);
          W.cand_[static_cast<std::size_t>(j)] = W.cand_[static_cast<std::size_t>(end)];
        }
        continue;
      }
      W.hc_(j) = householder_step(W.QR_.topLeftCorner(nr, end), j);
      W.hard_[static_cast<std::size_t>(j)] = r;
      W.hard_side_[static_cast<std::size_t>(j)] = sides[c];
      in_hard(r) = 1;
      state(r) = sides[c];
      ++j;
    }
    W.n_hard_ = j;
    int added = j - j0;
    for (int c = mm; c < m; ++c) {  // no room left in the block: one at a time
      if (append_hard(rows[c], sides[c]))
        ++added;
      else if (role(rows[c]) != Role::frozen)
        state(rows[c]) = HqpRowState::free;
    }
    return added;
  }

  // Removes working-set entry j and refactors the columns after it (those before are
  // unchanged: reflector i depends only on columns 0..i).
  void remove_hard(int j) {
    mq_valid = false;
    // a smaller working set: a row dependent on it before may not be now
    std::fill(W.dependent_.begin(), W.dependent_.end(), std::int8_t{0});
    const int r = W.hard_[static_cast<std::size_t>(j)];
    in_hard(r) = 0;
    state(r) = HqpRowState::free;
    int m = 0;
    for (int i = j + 1; i < W.n_hard_; ++i, ++m) {
      W.scratch_[static_cast<std::size_t>(m)] = W.hard_[static_cast<std::size_t>(i)];
      W.scratch_side_[static_cast<std::size_t>(m)] = W.hard_side_[static_cast<std::size_t>(i)];
      in_hard(W.hard_[static_cast<std::size_t>(i)]) = 0;
    }
    W.n_hard_ = j;
    append_batch(W.scratch_.data(), W.scratch_side_.data(), m);
  }

  // --- values ---
  // The levels whose row values a level's steps read: itself and the solved levels that
  // left bounds (a level that froze all its rows is not read until the end).
  bool live(int k, int last_level) const {
    return k == last_level || W.level_bounds_[static_cast<std::size_t>(k)] != 0 || !reuse;
  }
  // A x for the rows of levels 0..last_level (all: every level, else the live ones), a
  // level at a time (column-major products).
  void update_values(int last_level, bool all = false) {
    for (int k = 0; k <= last_level; ++k)
      if (all || live(k, last_level))
        W.value_.segment(W.offset_[static_cast<std::size_t>(k)], P.rows(k)).noalias() = P.level(k).A * W.x;
  }
  // A p likewise, for the live levels.
  void update_slopes(int last_level) {
    for (int k = 0; k <= last_level; ++k)
      if (live(k, last_level))
        W.slope_.segment(W.offset_[static_cast<std::size_t>(k)], P.rows(k)).noalias() = P.level(k).A * W.p_;
  }
  // x += alpha p and the live levels' values with it.
  void take_step(double alpha) {
    W.x += alpha * W.p_;
    for (int k = 0; k <= level; ++k)
      if (live(k, level)) {
        const int begin = W.offset_[static_cast<std::size_t>(k)];
        W.value_.segment(begin, P.rows(k)) += alpha * W.slope_.segment(begin, P.rows(k));
      }
  }
  double bound_of(int r, HqpRowState side) const { return side == HqpRowState::upper ? W.up_(r) : W.lo_(r); }

  // --- one level ---
  void set_objective_rows() {
    mq_valid = false;
    n_obj = 0;
    const int begin = W.offset_[static_cast<std::size_t>(level)], end = W.offset_[static_cast<std::size_t>(level) + 1];
    for (int r = begin; r < end; ++r)
      if (state(r) != HqpRowState::free) {
        W.obj_[static_cast<std::size_t>(n_obj)] = r;
        W.target_(n_obj) = bound_of(r, state(r));
        ++n_obj;
      }
  }

  // The minimum-norm step p of the working-set least squares, in the null space of the
  // hard rows: min |M p - r|, C p = 0, M = objective rows, r = targets - M x.
  void compute_step() {
    W.p_.setZero();
    const int nh = W.n_hard_, nz = nr - nh, m = n_obj;
    if (m == 0 || nz <= 0) return;
    auto M = W.M_.topLeftCorner(m, nr);
    for (int a = 0; a < m; ++a) W.r_(a) = W.target_(a) - W.value_(W.obj_[static_cast<std::size_t>(a)]);
    if (!mq_valid || mq_nh != nh || !reuse) {
      for (int a = 0; a < m; ++a) M.row(a) = projected(W.obj_[static_cast<std::size_t>(a)]).transpose();  // A Z
      for (int i = 0; i < nh; ++i)  // M Q = M H_0 H_1 ... H_{nh-1}
        M.rightCols(nr - i).applyHouseholderOnTheRight(essential(i), W.hc_(i), W.work_.data());
      mq_valid = true;
      mq_nh = nh;
    }
    // Column-pivoted Householder QR of (M Q2)^T (nz x m): (M Q2)^T P = Q' [R'; 0].
    auto T = W.T_.topLeftCorner(nz, m);
    T = M.rightCols(nz).transpose();
    for (int a = 0; a < m; ++a) W.perm_[static_cast<std::size_t>(a)] = a;
    int rho = 0;
    const int kmax = std::min(nz, m);
    for (int k = 0; k < kmax; ++k) {
      int best = k;
      double best_norm = -1;
      for (int c = k; c < m; ++c) {
        const double nc = T.col(c).tail(nz - k).squaredNorm();
        if (nc > best_norm) {
          best_norm = nc;
          best = c;
        }
      }
      if (!(std::sqrt(best_norm) > rank_thr)) break;
      if (best != k) {
        T.col(k).swap(T.col(best));
        std::swap(W.perm_[static_cast<std::size_t>(k)], W.perm_[static_cast<std::size_t>(best)]);
      }
      W.hc2_(k) = householder_step(T, k);
      rho = k + 1;
    }
    if (rho == 0) return;
    // (P' r) and the least squares [R11 R12]^T y1 = P' r.
    auto s = W.s_.head(m);
    for (int a = 0; a < m; ++a) s(a) = W.r_(W.perm_[static_cast<std::size_t>(a)]);
    auto y1 = W.v_.head(rho);
    if (rho == m) {
      y1 = s;
      T.topLeftCorner(rho, rho).triangularView<Eigen::Upper>().transpose().solveInPlace(y1);
    } else {
      auto K = W.K_.topLeftCorner(m, rho);
      K.setZero();
      for (int i = 0; i < rho; ++i)
        for (int c = i; c < m; ++c) K(c, i) = T(i, c);
      for (int i = 0; i < rho; ++i) {
        W.hc3_(i) = householder_step(K, i);
        reflect_columns(s.tail(m - i), K.col(i).tail(m - i - 1), W.hc3_(i));
      }
      y1 = s.head(rho);
      K.topLeftCorner(rho, rho).triangularView<Eigen::Upper>().solveInPlace(y1);
    }
    // w = Q' [y1; 0] (nz), then p_r = Q [0; w] and p = Z p_r.
    auto p = W.pz_.head(nr);
    p.head(nh).setZero();
    p.tail(nz).head(rho) = y1;
    p.tail(nz).tail(nz - rho).setZero();
    auto w = p.tail(nz);
    for (int k = rho - 1; k >= 0; --k)
      reflect_columns(w.tail(nz - k), T.col(k).tail(nz - k - 1), W.hc2_(k));
    for (int i = nh - 1; i >= 0; --i)
      reflect_columns(p.tail(nr - i), essential(i), W.hc_(i));
    if (z_identity)
      W.p_ = p;
    else
      W.p_.noalias() = Z() * p;
  }

  // The longest step along p (<= 1) that keeps every bound row and every free row of this
  // level inside its bounds; the row that blocks it (-1: none).
  double ratio_test(int& block, HqpRowState& side) {
    block = -1;
    double alpha = 1.0;
    const double pnorm = W.p_.norm();
    const int end = W.offset_[static_cast<std::size_t>(level) + 1];
    update_slopes(level);
    for (int r = 0; r < end; ++r) {
      const bool candidate = (role(r) == Role::bound && !in_hard(r) && !W.dependent_[static_cast<std::size_t>(r)]) ||
                             (role(r) == Role::pending && state(r) == HqpRowState::free);
      if (!candidate) continue;
      const double d = W.slope_(r);
      if (!(std::abs(d) > 1e-13 * W.row_norm_(r) * pnorm)) continue;
      double a;
      HqpRowState s;
      if (d > 0) {
        if (!std::isfinite(W.up_(r))) continue;
        a = (W.up_(r) - W.value_(r)) / d;
        s = HqpRowState::upper;
      } else {
        if (!std::isfinite(W.lo_(r))) continue;
        a = (W.lo_(r) - W.value_(r)) / d;
        s = HqpRowState::lower;
      }
      a = std::max(a, 0.0);
      if (a < alpha) {
        alpha = a;
        block = r;
        side = s;
      }
    }
    return alpha;
  }

  // At a working-set optimum: the row whose multiplier has the wrong sign the most
  // (-1: none, the level is solved). hard = true for a hard working-set entry (index j).
  int worst_multiplier(bool& hard) {
    const int nh = W.n_hard_;
    // g = A_k' e, e the objective rows' slacks (0 elsewhere): one column-major product
    // over the level, not a strided row at a time
    const int begin = W.offset_[static_cast<std::size_t>(level)];
    auto e = W.slack_.head(P.rows(level));
    e.setZero();
    double scale = 1.0;
    for (int a = 0; a < n_obj; ++a) {
      const int r = W.obj_[static_cast<std::size_t>(a)];
      const double w = W.value_(r) - W.target_(a);
      e(r - begin) = w;
      scale += std::abs(w) * W.row_norm_(r);
    }
    W.g_.noalias() = P.level(level).A.transpose() * e;
    const double thr = dual * scale;
    double worst = thr;
    int which = -1;
    for (int a = 0; a < n_obj; ++a) {  // objective rows: the slack's sign (-w is the multiplier)
      const int r = W.obj_[static_cast<std::size_t>(a)];
      if (raw_lower(r) == raw_upper(r)) continue;  // an equality stays
      const double w = W.value_(r) - W.target_(a);
      const double v = (state(r) == HqpRowState::lower ? w : -w) * W.row_norm_(r);
      if (v > worst) {
        worst = v;
        which = a;
        hard = false;
      }
    }
    if (nh > 0) {  // g = C' nu: Q' g = [R nu; 0]
      auto v = W.v_.head(nr);
      if (z_identity)
        v = W.g_;
      else
        v.noalias() = Z().transpose() * W.g_;
      for (int i = 0; i < nh; ++i)
        reflect_columns(v.tail(nr - i), essential(i), W.hc_(i));
      W.QR_.topLeftCorner(nh, nh).triangularView<Eigen::Upper>().solveInPlace(v.head(nh));
      for (int j = 0; j < nh; ++j) {
        const int r = W.hard_[static_cast<std::size_t>(j)];
        const double nu = v(j) * W.row_norm_(r);
        const double bad = W.hard_side_[static_cast<std::size_t>(j)] == HqpRowState::lower ? -nu : nu;
        if (bad > worst) {
          worst = bad;
          which = j;
          hard = true;
        }
      }
    }
    return which;
  }

  void drop_objective_row(int a) {
    const int r = W.obj_[static_cast<std::size_t>(a)];
    if (state(r) == HqpRowState::lower && W.value_(r) > W.up_(r) + feas) {
      state(r) = HqpRowState::upper;
      W.target_(a) = W.up_(r);
      return;
    }
    if (state(r) == HqpRowState::upper && W.value_(r) < W.lo_(r) - feas) {
      state(r) = HqpRowState::lower;
      W.target_(a) = W.lo_(r);
      return;
    }
    state(r) = HqpRowState::free;
    --n_obj;
    W.obj_[static_cast<std::size_t>(a)] = W.obj_[static_cast<std::size_t>(n_obj)];
    W.target_(a) = W.target_(n_obj);
    if (a != n_obj) W.M_.row(a).head(nr) = W.M_.row(n_obj).head(nr);  // the kept M Q follows
  }

  // A bound that blocked a step enters the working set; the kept M Q takes its reflector.
  // One that cannot enter (its row dependent on the working set's within the rank
  // threshold, so its slope along any step in their null space is rounding) blocks no
  // step until the working set shrinks: else it stops every step at alpha = 0 without
  // entering, to the iteration cap (the jump's release, docs/hqp.md sec. 6.17).
  void add_blocking_bound(int r, HqpRowState side) {
    const int j = W.n_hard_;
    if (!append_hard(r, side)) {
      W.dependent_[static_cast<std::size_t>(r)] = 1;
      return;
    }
    if (!mq_valid || mq_nh != j) return;
    W.M_.topLeftCorner(n_obj, nr).rightCols(nr - j).applyHouseholderOnTheRight(essential(j), W.hc_(j), W.work_.data());
    mq_nh = j + 1;
  }
  // A row of the level that blocked a step enters the objective at that bound.
  void add_objective_row(int r, HqpRowState side) {
    state(r) = side;
    W.obj_[static_cast<std::size_t>(n_obj)] = r;
    W.target_(n_obj) = bound_of(r, side);
    if (mq_valid) {
      auto m = W.M_.row(n_obj).head(nr);
      m = projected(r).transpose();
      for (int i = 0; i < mq_nh; ++i) m.tail(nr - i).applyHouseholderOnTheRight(essential(i), W.hc_(i), W.work_.data());
    }
    ++n_obj;
  }

  // Level start: its rows' objective states (violated rows in, others from the warm
  // start), and the bound rows of the previous solve's active set that are tight now.
  void start_level() {
    const HqpLevel& L = P.level(level);
    std::fill(W.dependent_.begin(), W.dependent_.end(), std::int8_t{0});
    rank_thr = W.settings.rank_threshold * std::max(L.A.norm(), 1e-300);
    if (warm && level > 0 && level < 64) {
      // The bounds of the working set are those that ended this level in the previous
      // solve, where they are tight now (any tight, independent subset is a valid
      // working set at a feasible point; the rest will block a step if they must).
      for (int j = 0; j < W.n_hard_; ++j) {
        const int r = W.hard_[static_cast<std::size_t>(j)];
        in_hard(r) = 0;
        state(r) = HqpRowState::free;
      }
      W.n_hard_ = 0;
      const std::uint64_t bit = std::uint64_t{1} << level;
      int m = 0;
      for (int r = 0; r < W.offset_[static_cast<std::size_t>(level)]; ++r) {
        if (role(r) != Role::bound || !(W.prev_mask_[static_cast<std::size_t>(r)] & bit)) continue;
        const HqpRowState s = W.prev_side_[static_cast<std::size_t>(r)];
        if (s != HqpRowState::free && std::abs(W.value_(r) - bound_of(r, s)) <= feas) {
          W.scratch_[static_cast<std::size_t>(m)] = r;
          W.scratch_side_[static_cast<std::size_t>(m)] = s;
          ++m;
        }
      }
      append_batch(W.scratch_.data(), W.scratch_side_.data(), m);
    }
    const int begin = W.offset_[static_cast<std::size_t>(level)], end = W.offset_[static_cast<std::size_t>(level) + 1];
    for (int r = begin; r < end; ++r) {
      const double val = W.value_(r), lo = W.lo_(r), up = W.up_(r);
      const HqpRowState warm = W.prev_own_[static_cast<std::size_t>(r)];
      if (lo == up || val < lo - feas)
        state(r) = HqpRowState::lower;
      else if (val > up + feas)
        state(r) = HqpRowState::upper;
      // A row that ended the last solve at a bound starts there again only if that bound is
      // still near (within 1 + |a x|): a step to a bound moved far away (a bound opened to
      // 1e9 to switch it off) would take x there and back, and the rounding of that trip
      // (1e9 x 1e-16) would show in the levels above (docs/hqp.md sec. 3, warm start).
      else if (warm == HqpRowState::lower && std::isfinite(lo) && val - lo <= 1.0 + std::abs(val))
        state(r) = HqpRowState::lower;
      else if (warm == HqpRowState::upper && std::isfinite(up) && up - val <= 1.0 + std::abs(val))
        state(r) = HqpRowState::upper;
      else
        state(r) = HqpRowState::free;
    }
    set_objective_rows();
    // The level's rows in the reduced coordinates: in one product when most of them are
    // in the objective, else each when it is first needed (projected()).
    if (2 * n_obj >= end - begin && reuse) {
      if (z_identity)
        W.AZT_.middleCols(begin, end - begin) = L.A.transpose();
      else
        W.AZT_.block(0, begin, nr, end - begin).noalias() = Z().transpose() * L.A.transpose();
      for (int r = begin; r < end; ++r) W.az_serial_[static_cast<std::size_t>(r)] = W.z_serial_;
    }
  }

  // Level end: its slack, then its rows frozen (nonzero slack, equalities: their value is
  // kept) or turned into bounds for the levels below (zero slack).
  void finish_level() {
    const int begin = W.offset_[static_cast<std::size_t>(level)], end = W.offset_[static_cast<std::size_t>(level) + 1];
    double sum = 0;
    int n_new = 0;
    const int nh = W.n_hard_;
    // the bound rows in the working set, to re-append after the new frozen rows
    int n_bounds = 0;
    for (int j = 0; j < nh; ++j) {
      W.scratch_[static_cast<std::size_t>(n_bounds)] = W.hard_[static_cast<std::size_t>(j)];
      W.scratch_side_[static_cast<std::size_t>(n_bounds)] = W.hard_side_[static_cast<std::size_t>(j)];
      in_hard(W.hard_[static_cast<std::size_t>(j)]) = 0;
      ++n_bounds;
    }
    W.n_hard_ = 0;
    const bool last = level + 1 == P.levels();  // no level below needs the frozen rows' QR
    for (int r = begin; r < end; ++r) {
      const double val = W.value_(r), lo = W.lo_(r), up = W.up_(r);
      const double w = val < lo ? val - lo : (val > up ? val - up : 0.0);
      sum += w * w;
      W.own_[static_cast<std::size_t>(r)] = state(r);
      // a row without a finite bound (the torque-rate level off) can never block a step:
      // its level need not be kept live for it (A x and A p of its rows at every step)
      const bool bounded = std::isfinite(lo) || std::isfinite(up);
      if (last) {
        role(r) = (lo == up || std::abs(w) > feas) ? Role::frozen : Role::bound;
        if (role(r) == Role::bound && bounded) W.level_bounds_[static_cast<std::size_t>(level)] = 1;
        continue;
      }
      if (lo == up || std::abs(w) > feas) {
        role(r) = Role::frozen;
        state(r) = val < lo ? HqpRowState::lower : (val > up ? HqpRowState::upper : HqpRowState::lower);
        W.lo_(r) = W.up_(r) = val;
        W.scratch2_[static_cast<std::size_t>(n_new)] = r;
        W.scratch2_side_[static_cast<std::size_t>(n_new)] = state(r);
        ++n_new;
      } else {
        role(r) = Role::bound;
        if (bounded) W.level_bounds_[static_cast<std::size_t>(level)] = 1;
        W.lo_(r) = std::min(lo, val);
        W.up_(r) = std::max(up, val);
        if (state(r) != HqpRowState::free && std::abs(val - bound_of(r, state(r))) <= feas) {
          W.scratch_[static_cast<std::size_t>(n_bounds)] = r;
          W.scratch_side_[static_cast<std::size_t>(n_bounds)] = state(r);
          ++n_bounds;
        }
        state(r) = HqpRowState::free;
      }
    }
    if (!last) {
      // The frozen rows in the reduced coordinates, (F Z)' = Q' [R; 0]: the new basis is
      // Z Q'[:, r:] (r = their rank), and the bounds are factored again in it.
      append_batch(W.scratch2_.data(), W.scratch2_side_.data(), n_new);
      const int rank = W.n_hard_, left = nr - rank;
      for (int j = 0; j < rank; ++j) in_hard(W.hard_[static_cast<std::size_t>(j)]) = 0;
      if (rank > 0) {
        auto N = W.N_.topLeftCorner(nr, left);
        N.topRows(rank).setZero();
        N.bottomRows(left).setIdentity();
        for (int i = rank - 1; i >= 0; --i)
          reflect_columns(N.bottomRows(nr - i), essential(i), W.hc_(i));
        if (z_identity) {
          W.Z2_.leftCols(left) = N;
        } else {
          W.Z2_.leftCols(left).noalias() = Z() * N;
        }
        W.Zf_.swap(W.Z2_);
        nr = left;
        z_identity = false;
        basis_changed();
      }
      W.n_hard_ = 0;
      if (warm && level + 1 < 64) {
        // the next level starts from its own working set of the previous solve
        for (int b = 0; b < n_bounds; ++b) state(W.scratch_[static_cast<std::size_t>(b)]) = HqpRowState::free;
      } else {
        append_batch(W.scratch_.data(), W.scratch_side_.data(), n_bounds);
      }
    }
    W.violation(level) = std::sqrt(sum);
  }

  // The working set's bounds at the end of a level (before the next one starts).
  void record_level_end() {
    if (level >= 64) return;
    const std::uint64_t bit = std::uint64_t{1} << level;
    for (int j = 0; j < W.n_hard_; ++j) {
      const auto r = static_cast<std::size_t>(W.hard_[static_cast<std::size_t>(j)]);
      W.mask_[r] |= bit;
      W.side_[r] = W.hard_side_[static_cast<std::size_t>(j)];
    }
  }

  HqpStatus solve() {
    W.iterations = 0;
    W.level_iterations.setZero();
    W.failed_level = -1;
    const double inf = std::numeric_limits<double>::infinity();
    if (P.variables() != W.n_ || P.total_rows() != W.rows_ ||
        P.levels() + 1 != static_cast<int>(W.offset_.size())) {
      W.status = HqpStatus::invalid_input;
      W.x = W.x_last_good;
      return W.status;
    }
    for (int k = 0; k < P.levels(); ++k) {
      const HqpLevel& L = P.level(k);
      bool ok = L.A.allFinite();
      for (int i = 0; ok && i < L.lower.size(); ++i)
        ok = !std::isnan(L.lower(i)) && !std::isnan(L.upper(i)) && L.lower(i) <= L.upper(i) && L.lower(i) < inf &&
             L.upper(i) > -inf;
      if (!ok) {
        W.failed_level = k;
        W.status = HqpStatus::invalid_input;
        W.x = W.x_last_good;
        return W.status;
      }
    }
    warm = W.settings.warm_start && W.have_previous_ && W.x.allFinite();
    if (!warm) {  // from the caller's cold start (default 0): any x is a valid start
      if (W.cold_start.size() == W.n_ && W.cold_start.allFinite()) W.x = W.cold_start;
      else W.x.setZero();
    }
    for (int r = 0; r < W.rows_; ++r) {
      const auto ru = static_cast<std::size_t>(r);
      if (!warm) {
        W.prev_mask_[ru] = 0;
        W.prev_own_[ru] = HqpRowState::free;
      }
      W.mask_[ru] = 0;
      role(r) = Role::pending;
      in_hard(r) = 0;
      state(r) = HqpRowState::free;
      W.lo_(r) = raw_lower(r);
      W.up_(r) = raw_upper(r);
    }
    // the rows' norms a level at a time, column by column (contiguous, not strided rows)
    for (int k = 0; k < P.levels(); ++k) {
      const Eigen::MatrixXd& A = P.level(k).A;
      auto norms = W.row_norm_.segment(W.offset_[static_cast<std::size_t>(k)], A.rows());
      norms.setZero();
      for (Eigen::Index c = 0; c < A.cols(); ++c) norms += A.col(c).cwiseAbs2();
      norms = norms.cwiseSqrt();
    }
    W.n_hard_ = 0;
    nr = n;
    z_identity = true;
    basis_changed();  // the rows changed since the last solve
    std::fill(W.level_bounds_.begin(), W.level_bounds_.end(), std::int8_t{0});
    HqpStatus status = HqpStatus::optimal;
    for (level = 0; level < P.levels(); ++level) {
      update_values(level);
      start_level();
      for (;;) {
        if (W.iterations >= W.settings.max_iterations) {
          status = HqpStatus::iteration_limit;
          W.failed_level = level;
          break;
        }
        ++W.iterations;
        ++W.level_iterations(level);
        compute_step();
        int block = -1;
        HqpRowState side = HqpRowState::free;
        // a step below rounding (the working set is already optimal) is no step: taking
        // it would let rows that sit on their bounds block it for nothing
        const bool moves = W.p_.norm() > 1e-12 * (1.0 + W.x.norm());
        const double alpha = moves ? ratio_test(block, side) : 1.0;
        if (moves) take_step(alpha);
        if (block >= 0) {  // a bound or a free row of this level stops the step
          if (role(block) == Role::bound)
            add_blocking_bound(block, side);
          else
            add_objective_row(block, side);
          continue;
        }
        bool hard = false;
        const int which = worst_multiplier(hard);
        if (which < 0) break;
        if (hard)
          remove_hard(which);
        else
          drop_objective_row(which);
      }
      if (status == HqpStatus::iteration_limit) break;
      record_level_end();
      finish_level();
      if (P.level(level).hard && W.violation(level) > 0 && status == HqpStatus::optimal) {
        // nonzero only if some |w_i| > feas (smaller slacks are rounding, not violation)
        const int begin = W.offset_[static_cast<std::size_t>(level)], end = W.offset_[static_cast<std::size_t>(level) + 1];
        bool violated = false;
        for (int r = begin; r < end; ++r) {
          const double val = W.value_(r), lo = raw_lower(r), up = raw_upper(r);
          violated = violated || val < lo - feas || val > up + feas;
        }
        if (violated) {
          status = HqpStatus::infeasible;
          W.failed_level = level;
        }
      }
    }
    // Violations of every level at x and the active set (also after a cap).
    update_values(P.levels() - 1, true);
    for (int k = 0; k < P.levels(); ++k) {
      double sum = 0;
      for (int r = W.offset_[static_cast<std::size_t>(k)]; r < W.offset_[static_cast<std::size_t>(k) + 1]; ++r) {
        const double val = W.value_(r), lo = raw_lower(r), up = raw_upper(r);
        const double w = val < lo ? val - lo : (val > up ? val - up : 0.0);
        sum += w * w;
      }
      W.violation(k) = std::sqrt(sum);
    }
    // The active set at x: equalities and violated rows, and the rows held at a bound.
    for (int r = 0; r < W.rows_; ++r) {
      const double val = W.value_(r), lo = raw_lower(r), up = raw_upper(r);
      HqpRowState s = HqpRowState::free;
      if (lo == up || val <= lo + feas)
        s = HqpRowState::lower;
      else if (val >= up - feas)
        s = HqpRowState::upper;
      if (role(r) == Role::pending) s = state(r);  // a level the cap stopped before
      W.active_set[static_cast<std::size_t>(r)] = s;
    }
    if (status != HqpStatus::iteration_limit) {
      std::copy(W.mask_.begin(), W.mask_.end(), W.prev_mask_.begin());
      std::copy(W.side_.begin(), W.side_.end(), W.prev_side_.begin());
      std::copy(W.own_.begin(), W.own_.end(), W.prev_own_.begin());
    }
    if (!W.x.allFinite()) {
      status = HqpStatus::numerical_failure;
      W.x = W.x_last_good;
      W.have_previous_ = false;
    } else {
      W.have_previous_ = true;
    }
    W.status = status;
    if (status == HqpStatus::optimal) W.x_last_good = W.x;
    return status;
  }
};

HqpStatus solve_hqp(const HqpProblem& problem, HqpWorkspace& ws) {
  HqpSolver solver(problem, ws);
  return solver.solve();
}

}  // namespace sotvsa::sot
