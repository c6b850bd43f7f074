// A strict hierarchy of acceleration tasks solved for the joint torques (the stack of
// tasks of Geoffroy et al. 2014, sec. II-B, corrected: docs/wholebody.md sec. 3, 4, 6).
//
// Each level i is an affine task e_i_dd = G_i tau + mu_i (m_i x na; from ContactDynamics:
// G_i = J_i B, mu_i = J_i qdd_0 + a_i) with a desired acceleration e_i*. Levels are solved
// in priority order; a lower level acts only in the freedom the higher ones leave.
//
// The one idea, in the null-space-basis (Z) form:
//   Z = I,  tau = 0
//   for each level:  r = e_i* - (mu_i + G_i tau)          (the drift INCLUDES the torques
//                    X = G_i Z                             of the higher levels)
//                    tau += Z (X)^+ r                       (damped: (X'X + l^2 I)^-1 X' r)
//                    Z  <- Z null(X)
// with the rank of X decided by an ABSOLUTE threshold eps |G_i| on the unprojected task
// (a relative one would invert rounding noise once the freedom is used up), and Z always
// from the undamped SVD (a damped inverse is no projector: lower tasks would leak into
// higher ones). The update Z y lies in the freedom left by the higher levels by
// construction, so their accelerations never change, damping or not.
//
// Metric: which torque realises the accelerations. Moore-Penrose minimises |tau|; the
// support-consistent metric W = Phi (Khatib/Sentis; Phi = S B, PSD) minimises
// tau' Phi tau = qdd_tau' A qdd_tau and puts no torque in ker Phi (the internal forces
// of a double support); a weighted metric takes any SPD W. All use one change of
// variables tau = T t (T = L^-T for W = L L', T = V_r S_r^-1/2 for Phi) and the plain
// recursion on G_i T. Task accelerations and residuals do not depend on the metric.
//
// Sizes (na, the task sizes) are fixed by the constructor, which allocates all the
// workspace; solve() allocates nothing and throws nothing.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "sot/math/symmetric_eigen.hpp"

#include <vector>

namespace sotvsa::sot {

enum class Metric {
  moore_penrose,       // min |tau|
  support_consistent,  // min tau' Phi tau, metric() = Phi (PSD)
  weighted,            // min tau' W tau, metric() = W (SPD)
};

struct HierarchySettings {
  Metric metric = Metric::moore_penrose;
  // Singular values of G_i Z below rank_threshold * |G_i T|_F count as zero (absolute per
  // level; the Frobenius norm bounds |G|_2 within sqrt(m_i)). 1e-8 allows for the error
  // that nested null-space bases accumulate.
  double rank_threshold = 1e-8;
  // Eigenvalues of Phi below this fraction of the largest count as zero (its kernel is
  // exact: the internal torques of a double support).
  double metric_rank_threshold = 1e-10;
};

// One level: what the caller fills each tick, and what solve() reports.
struct TaskLevel {
  Eigen::MatrixXd G;        // m x na
  Eigen::VectorXd mu;       // m
  Eigen::VectorXd ddx_ref;  // m, e* (desired task acceleration)
  double damping = 0.0;     // lambda of this level (units of G's singular values)
  // Variable damping (doc sec. 6), added to `damping`: lambda_v^2 = (1 - (s_min/eps_s)^2)
  // damping_max^2 when the smallest kept singular value s_min is below eps_s = damping_threshold
  // (0: off), so a level is damped only as it nears a singularity.
  double damping_max = 0.0;
  double damping_threshold = 0.0;
  // --- results ---
  Eigen::VectorXd ddx;      // achieved G tau + mu with the final tau
  double residual_norm = 0; // |ddx_ref - ddx|
  int rank = 0;             // rank this level used (0 when the freedom was exhausted)
  double applied_damping = 0; // lambda actually used (fixed and variable)
};

class TorqueHierarchy {
public:
  // na torques; task_sizes[i] rows for level i (priority order). Throws
  // std::invalid_argument naming what and which size.
  TorqueHierarchy(int na, const std::vector<int>& task_sizes, HierarchySettings settings = {});

  int na() const { return na_; }
  int levels() const { return static_cast<int>(levels_.size()); }
  TaskLevel& level(int i) { return levels_[static_cast<std::size_t>(i)]; }
  const TaskLevel& level(int i) const { return levels_[static_cast<std::size_t>(i)]; }
  const HierarchySettings& settings() const { return settings_; }
  // Phi (support_consistent) or W (weighted), na x na, filled by the caller before solve().
  Eigen::MatrixXd& metric() { return W_; }

  // Solves the levels as filled. Returns false (tau set to zero) if the metric is not
  // positive (semi-)definite or a result is not finite.
  bool solve();

  const Eigen::VectorXd& tau() const { return tau_; }
  // Freedom left after the last level (dimension of the final null-space basis).
  int free_dimension() const { return nz_; }

private:
  bool change_of_variables();
  // One level's update y and rank, and the next basis into Znext_ (returns its columns).
  int solve_tall(TaskLevel& level, double threshold, Eigen::Index m);
  int solve_wide(TaskLevel& level, double threshold, Eigen::Index m);
  static double damping_squared(TaskLevel& level, const Eigen::Ref<const Eigen::VectorXd>& sigma, double threshold);

  int na_;
  HierarchySettings settings_;
  std::vector<TaskLevel> levels_;
  Eigen::MatrixXd W_;           // metric
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::MatrixXd T_;           // tau = T t, na x nt
  int nt_ = 0;                  // dimension of t
  int nz_ = 0;                  // columns of the current null-space basis
  Eigen::MatrixXd Z_, Znext_;   // nt x nz bases (buffers nt x na)
  Eigen::MatrixXd GT_;          // G_i T (m_max x na)
  Eigen::MatrixXd XV_, V_;      // Jacobi SVD of G_i T Z (m_max x na, na x na)
  Eigen::MatrixXd XT_, Vm_;     // wide levels: Jacobi SVD of (G_i T Z)^T (na x m_max, m_max x m_max)
  Eigen::MatrixXd range_;       // wide levels: kept right singular vectors, then their Householder QR
  Eigen::VectorXd householder_tau_, work_;
  Eigen::MatrixXd Vnull_;       // null columns of V, contiguous
  Eigen::VectorXd sigma_, r_, y_, t_, tau_, Zy_;
  SymmetricEigen phi_eig_;  // of Phi (fixed size na)
};

}  // namespace sotvsa::sot
