// Independent references for the compliance tests: explicit calJ (m^2 rows), KKT statics,
// lexicographic least squares, exhaustive active-set enumeration, and the planar 3-link
// leg of compliance.md sec. 8. They share no code with entities/compliance/math and use
// other decompositions (COD, FullPivLU) so that a common mistake cannot hide.
#pragma once

#include "measured.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace compliance_test {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// The compliance tests report and bound their measured figures with these
// (tests/support/measured.hpp).
using sotvsa::test::report;
using sotvsa::test::worst_below;

inline MatrixXd random_matrix(Eigen::Index r, Eigen::Index c, std::mt19937& rng, double scale = 1.0) {
  std::normal_distribution<double> n(0.0, scale);
  MatrixXd M(r, c);
  for (Eigen::Index j = 0; j < c; ++j)
    for (Eigen::Index i = 0; i < r; ++i) M(i, j) = n(rng);
  return M;
}
inline VectorXd random_uniform(Eigen::Index n, double lo, double hi, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(lo, hi);
  VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}
inline MatrixXd random_psd(int m, std::mt19937& rng, double scale) {
  const MatrixXd A = random_matrix(m, m, rng, scale);
  return A * A.transpose();
}
inline MatrixXd selection(int nv, int na) {
  MatrixXd S = MatrixXd::Zero(na, nv);
  S.rightCols(na).setIdentity();
  return S;
}

// calJ = [c_1 (x) c_1, ..., c_na (x) c_na] (m^2 x na): calJ Gamma = vec(J D J^T).
inline MatrixXd explicit_calJ(const MatrixXd& J) {
  const Eigen::Index m = J.rows();
  MatrixXd C(m * m, J.cols());
  for (Eigen::Index j = 0; j < J.cols(); ++j)
    for (Eigen::Index b = 0; b < m; ++b)
      for (Eigen::Index a = 0; a < m; ++a) C(a + b * m, j) = J(a, j) * J(b, j);
  return C;
}
inline VectorXd vec(const MatrixXd& g) { return Eigen::Map<const VectorXd>(g.data(), g.size()); }

// The minimum-norm least-squares solution by a complete orthogonal decomposition.
inline VectorXd min_norm_ls(const MatrixXd& A, const VectorXd& b, double threshold = 1e-10) {
  Eigen::CompleteOrthogonalDecomposition<MatrixXd> cod(A);
  cod.setThreshold(threshold);
  return cod.solve(b);
}
// An orthonormal basis of ker A (FullPivLU kernel, orthonormalised by QR).
inline MatrixXd kernel_basis(const MatrixXd& A, double threshold) {
  Eigen::FullPivLU<MatrixXd> lu(A);
  lu.setThreshold(threshold);
  if (lu.rank() == A.cols()) return MatrixXd(A.cols(), 0);
  const MatrixXd K = lu.kernel();
  Eigen::HouseholderQR<MatrixXd> qr(K);
  return qr.householderQ() * MatrixXd::Identity(K.rows(), K.cols());
}

// Lexicographic least squares: level k minimises ||A_k x - b_k|| over the optima of the
// levels above; the minimum-norm x of the last optimum set.
inline VectorXd lexicographic_ls(const std::vector<MatrixXd>& A, const std::vector<VectorXd>& b) {
  const Eigen::Index n = A[0].cols();
  VectorXd x = VectorXd::Zero(n);
  MatrixXd N = MatrixXd::Identity(n, n);
  for (std::size_t k = 0; k < A.size() && N.cols() > 0; ++k) {
    const MatrixXd AN = A[k] * N;
    const double tol = 1e-9 * A[k].norm();
    x += N * min_norm_ls(AN, b[k] - A[k] * x, tol / std::max(AN.norm(), 1e-300));
    N = N * kernel_basis(AN, tol / std::max(AN.cwiseAbs().maxCoeff(), 1e-300));
  }
  return x;
}

// Statics of a robot with locked motors and springs D_Gamma on rigid supports J_S, under a
// task force f: unknowns (Delta q, tau_s, lambda),
//     S Delta q = D tau_s,   S^T tau_s = J^T f + J_S^T lambda,   J_S Delta q = 0,
// solved as one linear system (COD: lambda may be redundant). Returns gamma = dx/df.
inline MatrixXd kkt_task_compliance(const MatrixXd& J, const MatrixXd& JS, const VectorXd& Gamma) {
  const Eigen::Index nv = J.cols(), na = Gamma.size(), ns = JS.rows(), m = J.rows();
  const MatrixXd S = selection(static_cast<int>(nv), static_cast<int>(na));
  const Eigen::Index n = nv + na + ns;
  MatrixXd K = MatrixXd::Zero(na + nv + ns, n);
  K.block(0, 0, na, nv) = S;
  K.block(0, nv, na, na) = -MatrixXd(Gamma.asDiagonal());
  K.block(na, nv, nv, na) = S.transpose();
  if (ns > 0) {
    K.block(na, nv + na, nv, ns) = -JS.transpose();
    K.block(na + nv, 0, ns, nv) = JS;
  }
  MatrixXd rhs = MatrixXd::Zero(na + nv + ns, m);
  rhs.block(na, 0, nv, m) = J.transpose();
  Eigen::CompleteOrthogonalDecomposition<MatrixXd> cod(K);
  cod.setThreshold(1e-12);
  const MatrixXd x = cod.solve(rhs);
  return J * x.topRows(nv);
}

// min 1/2 x'Hx - g'x, lo <= x <= hi, E^T x = E^T x0, by trying all 3^n faces (each
// variable at its lower bound, its upper bound, or free): the optimum is the minimiser of
// its face, so the best feasible face minimiser is the global optimum.
inline VectorXd enumerate_box_qp(const MatrixXd& H, const VectorXd& g, const VectorXd& lo, const VectorXd& hi,
                                 const MatrixXd& E, const VectorXd& x0, double* best_objective = nullptr) {
  const int n = static_cast<int>(H.rows());
  const Eigen::Index ne = E.cols();
  const VectorXd c = E.transpose() * x0;
  int faces = 1;
  for (int i = 0; i < n; ++i) faces *= 3;
  double best = std::numeric_limits<double>::infinity();
  VectorXd best_x = x0;
  std::vector<int> state(static_cast<std::size_t>(n));
  for (int f = 0; f < faces; ++f) {
    int code = f, nf = 0;
    for (int i = 0; i < n; ++i) {
      state[static_cast<std::size_t>(i)] = code % 3;  // 0 free, 1 lower, 2 upper
      code /= 3;
      nf += state[static_cast<std::size_t>(i)] == 0;
    }
    VectorXd x = VectorXd::Zero(n);
    std::vector<int> free;
    for (int i = 0; i < n; ++i) {
      const int s = state[static_cast<std::size_t>(i)];
      if (s == 0) free.push_back(i);
      else x[i] = s == 1 ? lo[i] : hi[i];
    }
    MatrixXd K = MatrixXd::Zero(nf + ne, nf + ne);
    VectorXd r = VectorXd::Zero(nf + ne);
    const VectorXd Hx = H * x;
    for (int a = 0; a < nf; ++a) {
      for (int b = 0; b < nf; ++b) K(a, b) = H(free[a], free[b]);
      for (Eigen::Index e = 0; e < ne; ++e) K(a, nf + e) = K(nf + e, a) = E(free[a], e);
      r[a] = g[free[a]] - Hx[free[a]];
    }
    if (ne > 0) r.tail(ne) = c - E.transpose() * x;
    if (nf + ne > 0) {  // (a vertex of the box has nothing to solve)
      Eigen::CompleteOrthogonalDecomposition<MatrixXd> cod(K);
      const VectorXd sol = cod.solve(r);
      for (int a = 0; a < nf; ++a) x[free[a]] = sol[a];
    }
    if (ne > 0 && (E.transpose() * x - c).norm() > 1e-10 * (1 + c.norm())) continue;  // face misses the equalities
    bool inside = true;
    for (int i = 0; i < n; ++i) inside = inside && x[i] >= lo[i] - 1e-14 && x[i] <= hi[i] + 1e-14;
    if (!inside) continue;
    const double obj = 0.5 * x.dot(H * x) - g.dot(x);
    if (obj < best) {
      best = obj;
      best_x = x;
    }
  }
  if (best_objective) *best_objective = best;
  return best_x;
}

// The planar 3-link leg of compliance.md sec. 8: pelvis (x_b, z_b, phi_b), hip, knee,
// ankle; absolute link angles from the downward vertical, counter-clockwise. The task is
// the trunk point 0.30 m above the hip, e = (T_x, T_z, phi_b); the support is the sole
// pose (x, z, angle).
struct PlanarLeg {
  static constexpr double thigh = 0.40, shank = 0.40, foot = 0.08, trunk = 0.30;
  static VectorXd posture() {
    VectorXd q(6);
    q << 0, 0, 0, 0.4, -0.8, 0.4;
    return q;
  }
  // Task Jacobian (3 x 6) and support Jacobian (3 x 6), analytic.
  static MatrixXd task_jacobian(const VectorXd& q) {
    MatrixXd J = MatrixXd::Zero(3, 6);
    J(0, 0) = 1;
    J(0, 2) = -trunk * std::cos(q[2]);
    J(1, 1) = 1;
    J(1, 2) = -trunk * std::sin(q[2]);
    J(2, 2) = 1;
    return J;
  }
  static MatrixXd support_jacobian(const VectorXd& q) {
    const double a1 = q[2] + q[3], a2 = a1 + q[4], a3 = a2 + q[5];
    const double cx[3] = {thigh * std::cos(a1), shank * std::cos(a2), foot * std::cos(a3)};
    const double sz[3] = {thigh * std::sin(a1), shank * std::sin(a2), foot * std::sin(a3)};
    MatrixXd JS = MatrixXd::Zero(3, 6);
    JS(0, 0) = 1;
    JS(1, 1) = 1;
    // a link angle a_i depends on phi and the joints up to it
    for (int dof = 2; dof < 6; ++dof)
      for (int link = 0; link < 3; ++link)
        if (dof == 2 || dof - 3 <= link) {
          JS(0, dof) += cx[link];
          JS(1, dof) += sz[link];
        }
    for (int dof = 2; dof < 6; ++dof) JS(2, dof) = 1;
    return JS;
  }
  // With the sole fixed at the pose of posture(): the task as a function of the joints.
  static VectorXd task_on_fixed_foot(const Eigen::Vector3d& joints) {
    const VectorXd q0 = posture();
    const double a3 = q0[2] + q0[3] + q0[4] + q0[5];
    const double s0x = thigh * std::sin(q0[2] + q0[3]) + shank * std::sin(q0[2] + q0[3] + q0[4]) + foot * std::sin(a3) + q0[0];
    const double s0z = -thigh * std::cos(q0[2] + q0[3]) - shank * std::cos(q0[2] + q0[3] + q0[4]) - foot * std::cos(a3) + q0[1];
    const double b3 = a3, b2 = b3 - joints[2], b1 = b2 - joints[1], phi = b1 - joints[0];
    const double hx = s0x - foot * std::sin(b3) - shank * std::sin(b2) - thigh * std::sin(b1);
    const double hz = s0z + foot * std::cos(b3) + shank * std::cos(b2) + thigh * std::cos(b1);
    VectorXd e(3);
    e << hx - trunk * std::sin(phi), hz + trunk * std::cos(phi), phi;
    return e;
  }
  // Nonlinear static equilibrium under a task force f with the motors locked at the
  // posture's joints: (q - q0)_j = Gamma_j (J_e(q)^T f)_j, by fixed-point iteration.
  static Eigen::Vector3d equilibrium(const Eigen::Vector3d& Gamma, const Eigen::Vector3d& f) {
    const Eigen::Vector3d q0 = posture().tail<3>();
    Eigen::Vector3d q = q0;
    for (int it = 0; it < 200; ++it) {
      Eigen::Matrix3d Je;
      const double h = 1e-6;
      for (int j = 0; j < 3; ++j) {
        Eigen::Vector3d qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        Je.col(j) = (task_on_fixed_foot(qp) - task_on_fixed_foot(qm)) / (2 * h);
      }
      const Eigen::Vector3d next = q0 + Gamma.cwiseProduct(Je.transpose() * f);
      const double change = (next - q).cwiseAbs().maxCoeff();
      q = next;
      if (change < 1e-17) break;
    }
    return q;
  }
  // gamma by central differences of the equilibrium, force step h [N or N m].
  static MatrixXd nonlinear_compliance(const Eigen::Vector3d& Gamma, double h) {
    MatrixXd g(3, 3);
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d f = Eigen::Vector3d::Zero();
      f[i] = h;
      g.col(i) = (task_on_fixed_foot(equilibrium(Gamma, f)) - task_on_fixed_foot(equilibrium(Gamma, -f))) / (2 * h);
    }
    return g;
  }
};

}  // namespace compliance_test
