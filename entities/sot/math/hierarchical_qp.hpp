// A hierarchical quadratic program (HQP): levels of linear equalities and inequalities on
// the unknowns x (n), solved in strict priority order (docs/hqp.md).
//
// Level k holds rows  l_k <= A_k x <= u_k  (l == u: an equality; +-inf: one-sided). Each
// level minimises the squared violation of its rows (its slack w_k, the lexicographic form
// of Kanoun et al. 2011 and Escande, Mansard, Wieber 2014):
//   min |w_k|^2  s.t.  l_k <= A_k x - w_k <= u_k,   x optimal for the levels above.
// The one idea (Escande et al., sec. 3): the optimal slack of a level is unique, so once a
// level is solved its rows are frozen: a row with a nonzero slack (or an equality) keeps
// the value A_i x it reached, a row with zero slack becomes a hard bound for every lower
// level. A lower level therefore never degrades a higher one, inequalities included.
// A "regularisation" is one more level (e.g. x = 0 on the forces), a "hard" level is a
// level whose nonzero slack is reported as infeasible (the least-violating x is returned).
//
// Each level is a primal active-set method on its slack problem (Nocedal-Wright alg.
// 16.3; Escande et al. alg. 1, one level at a time, i.e. the cascade of Kanoun et al.
// with Escande's frozen slacks, not the full HQP's single sweep), in the coordinates
// x = x0 + Z x_r of the freedom the frozen rows leave (Z orthonormal, updated when a level
// ends). The working set holds the active hard bounds and, in the objective, the rows of
// the level that are violated or held at a bound. Each step is the minimum-norm solution of
// the working-set least squares in the null space of the active bounds (a Householder QR
// of their rows Z' c, appended to when a row blocks a step; a column-pivoted QR of the
// projected objective for the rank), then a ratio test; at a step's end the multipliers (of
// the bounds, and the slacks of the objective rows) decide which row leaves. Each level
// starts from the working set it ended with in the previous solve (warm start).
// What is factored is kept while it holds (docs/hqp.md sec. 6.5): the rows' Z' a_r until Z
// changes, and M Q across the steps that only add a row (one reflector more, as in the
// column-append update of a QR factorisation, Golub-Van Loan sec. 6.5).
//
// Model/Data: HqpProblem fixes the sizes once and the caller fills A, l, u each tick;
// HqpWorkspace preallocates everything; solve_hqp() allocates nothing and throws nothing.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace sotvsa::sot {

// One level of the hierarchy: rows l <= A x <= u.
struct HqpLevel {
  Eigen::MatrixXd A;      // m x n
  Eigen::VectorXd lower;  // m; -inf for no lower bound
  Eigen::VectorXd upper;  // m; +inf for no upper bound; lower == upper: an equality
  bool hard = false;      // a constraint level: a nonzero slack makes the solve infeasible
};

class HqpProblem {
public:
  // n unknowns; level_rows[k] rows for level k (priority order, k = 0 first). Levels are
  // zero with free bounds until filled. Throws std::invalid_argument naming the bad size.
  HqpProblem(int n, const std::vector<int>& level_rows);

  int variables() const { return n_; }
  int levels() const { return static_cast<int>(levels_.size()); }
  int rows(int k) const { return static_cast<int>(levels_[static_cast<std::size_t>(k)].A.rows()); }
  int total_rows() const { return total_rows_; }
  HqpLevel& level(int k) { return levels_[static_cast<std::size_t>(k)]; }
  const HqpLevel& level(int k) const { return levels_[static_cast<std::size_t>(k)]; }

private:
  int n_;
  int total_rows_ = 0;
  std::vector<HqpLevel> levels_;
};

struct HqpSettings {
  int max_iterations = 500;           // active-set iterations (steps) over all levels
  double feasibility_tolerance = 1e-9;  // a bound counts as met within this (units of A x)
  double rank_threshold = 1e-10;      // pivots below this times |A_k|_F count as zero (absolute)
  double dual_tolerance = 1e-10;      // a multiplier of the wrong sign below this (relative) is zero
  bool warm_start = true;             // start from the previous solve's active set and x
  // Keep the rows' projections Z' a_r while Z holds and the objective's M Q across the
  // steps that only add to the working set (docs/hqp.md sec. 6.5). false: every one
  // recomputed from scratch, the reference the tests compare the kept ones with.
  bool reuse_factorisations = true;
};

enum class HqpStatus {
  optimal,          // every level solved; every hard level satisfied
  infeasible,       // a hard level could not be satisfied: x is the least-violating one
  iteration_limit,  // the cap was hit in failed_level: x is feasible for the levels above it
  invalid_input,    // non-finite or crossed bounds (l > u) in failed_level (-1: the
                    // workspace was made for other sizes): x = x_last_good
  numerical_failure,  // a non-finite result (never seen; a guard): x = x_last_good
};
const char* to_string(HqpStatus s);

// The state of a row in the active set: free (strictly inside or not binding), held at its
// lower or its upper bound (for an equality: lower).
enum class HqpRowState : std::int8_t { free = 0, lower = 1, upper = 2 };

class HqpWorkspace {
public:
  explicit HqpWorkspace(const HqpProblem& problem, HqpSettings settings = {});

  HqpSettings settings;

  // --- results of the last solve ---
  HqpStatus status = HqpStatus::optimal;
  int failed_level = -1;  // the first infeasible hard level, or the capped / invalid one
  int iterations = 0;     // active-set steps of the last solve, all levels
  Eigen::VectorXi level_iterations;  // per level
  Eigen::VectorXd x;      // the solution (least-violating when infeasible)
  Eigen::VectorXd x_last_good;  // x of the last solve that returned optimal
  // Where a cold solve starts (n; default 0). Any x is a valid start (no phase 1); one near
  // the optimum saves steps, e.g. contact forces carrying the weight (docs/hqp.md sec. 6.5).
  Eigen::VectorXd cold_start;
  Eigen::VectorXd violation;    // per level: |w_k|, the norm of the slack at x
  // The active set at x, row by row (level 0's rows first): what the next solve starts from.
  std::vector<HqpRowState> active_set;
  int active_rows() const;  // rows not free (equalities included)
  int active_inequalities(const HqpProblem& problem) const;  // rows with l < u not free
  int level_offset(int k) const { return offset_[static_cast<std::size_t>(k)]; }
  HqpRowState state(int k, int i) const { return active_set[static_cast<std::size_t>(offset_[static_cast<std::size_t>(k)] + i)]; }
  // Forget the active set and x: the next solve is cold.
  void reset();
  // Whether the next solve starts warm (a solve since the last reset(), not a failed one).
  bool has_warm_start() const { return have_previous_; }

private:
  friend struct HqpSolver;
  friend class HqpWarmStart;  // hqp_warm_start.hpp
  enum class Role : std::int8_t { pending, bound, frozen };

  int n_, rows_;
  std::vector<int> offset_;     // first row of each level, and total
  std::vector<int> level_of_;   // level of each row
  std::vector<Role> role_;      // in the current solve
  std::vector<HqpRowState> state_;
  std::vector<std::int8_t> in_hard_;
  // Warm start, per row: the levels at whose end it was a bound in the working set (bit k)
  // and on which side; the state a level's own rows ended that level in. This solve's
  // and the previous one's.
  std::vector<std::uint64_t> mask_, prev_mask_;
  std::vector<HqpRowState> side_, prev_side_, own_, prev_own_;
  std::vector<int> scratch_, scratch2_, cand_;
  std::vector<HqpRowState> scratch_side_, scratch2_side_;
  std::vector<std::int8_t> dependent_;  // bound rows that cannot enter this level's working set
  bool have_previous_ = false;
  Eigen::VectorXd lo_, up_;     // bounds of the bound rows (frozen ones: their value)
  Eigen::VectorXd row_norm_, value_, slope_;
  // Hard working set: the active bounds and the Householder QR of their rows in the
  // reduced coordinates, column j = Z' a_r for r = hard_[j]: QR_ (n_r x ...), hc_. (At a
  // level's end the new frozen rows pass through it to update Z.)
  std::vector<int> hard_;
  std::vector<HqpRowState> hard_side_;
  int n_hard_ = 0;
  Eigen::MatrixXd QR_;
  Eigen::VectorXd hc_;
  // The objective rows of the current level, their targets, and the projected least squares.
  std::vector<int> obj_;
  // The rows in the reduced coordinates: column r = Z' a_r (n_r), computed when a row is
  // first needed under the current Z (az_serial_[r] == z_serial_) and kept until Z
  // changes, so a row projected at one level is not projected again at the next.
  Eigen::MatrixXd AZT_;   // n x rows
  std::vector<std::uint64_t> az_serial_;
  std::uint64_t z_serial_ = 0;
  std::vector<std::int8_t> level_bounds_;  // a solved level that left bound rows (not only frozen ones)
  // Z (n x n_r): an orthonormal basis of the null space of the frozen rows; the levels are
  // solved in x = x_0 + Z x_r. Z2_, N_: its update when a level freezes rows.
  Eigen::MatrixXd Zf_, Z2_, N_;
  Eigen::VectorXd pz_;
  Eigen::MatrixXd M_;     // m_max x n: objective rows, then times Q (kept across the steps that only append)
  Eigen::MatrixXd T_;     // n x m_max: (M Q2)^T, then its pivoted QR
  Eigen::MatrixXd K_;     // m_max x m_max: second QR when rank deficient
  Eigen::VectorXd target_, r_, hc2_, hc3_, colnorm_, s_;
  std::vector<int> perm_;
  Eigen::VectorXd p_, g_, nu_, v_, work_;
  Eigen::VectorXd slack_;  // m_max: a level's objective slacks (0 for its other rows)
};

// Solves problem into ws (x, status, violation, active set). Allocates nothing.
HqpStatus solve_hqp(const HqpProblem& problem, HqpWorkspace& ws);

}  // namespace sotvsa::sot
