// Contact-consistent dynamics: what the joint torques do to a robot held by rigid
// supports (Geoffroy et al. 2014, sec. II-A, corrected: docs/wholebody.md sec. 1 and 10).
//
// The one idea: eliminate the support forces. With f the force ON the robot,
//   A qdd + b = S^T tau + J_S^T f,     J_S qdd + a_S = 0,
// gives f and qdd as affine functions of tau, in closed form and without any nv x nv
// projector (Y = A^-1 J_S^T, Lambda_S = (J_S Y)^+):
//   B     = N_S A^-1 S^T = A^-1 S^T - Y Lambda_S (Y^T S^T)        (nv x na)
//   qdd_0 = -A^-1 b + Y f_0,   f_0 = Lambda_S (J_S A^-1 b - a_S)   (the state at tau = 0)
//   qdd   = qdd_0 + B tau,     f   = f_0 + F tau,   F = -Lambda_S Y^T S^T
//   Phi   = S B                (na x na, symmetric PSD: the support-consistent metric)
// N_S = I - A^-1 J_S^T Lambda_S J_S is the paper's N_c transposed (the printed one is wrong).
// Lambda_S is a pseudo-inverse, so redundant supports (a foot as 4 corner points: 12 rows
// of rank 6) work: f is then the minimum-norm force among the equivalent ones.
//
// Model/Data in one object: the sizes (nv, na = actuated joints, the last na velocities,
// contact rows) are fixed by the constructor, which allocates everything; compute()
// allocates nothing and throws nothing.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "sot/math/symmetric_eigen.hpp"

namespace sotvsa::sot {

class ContactDynamics {
public:
  // nv velocities of which the last na are actuated (S = [0 I_na]), contact_rows rows of
  // J_S (0: no support). Throws std::invalid_argument naming a bad size.
  ContactDynamics(int nv, int na, int contact_rows);

  // A (nv x nv, SPD), b (nv), J_S (contact_rows x nv), a_S = Jdot_S qd (contact_rows).
  // Returns false (results unspecified) if A is not positive definite or a result is not
  // finite. The sizes must be the constructor's (not checked here: the callers check).
  bool compute(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b,
               const Eigen::Ref<const Eigen::MatrixXd>& J_S, const Eigen::Ref<const Eigen::VectorXd>& a_S);

  int nv() const { return nv_; }
  int na() const { return na_; }
  int contact_rows() const { return nc_; }
  // Numerical rank of J_S A^-1 J_S^T (eigenvalues above 1e-10 of the largest).
  int contact_rank() const { return rank_; }

  const Eigen::MatrixXd& B() const { return B_; }             // nv x na
  const Eigen::VectorXd& qdd0() const { return qdd0_; }       // nv
  const Eigen::MatrixXd& Phi() const { return Phi_; }         // na x na
  const Eigen::VectorXd& f0() const { return f0_; }           // contact_rows
  const Eigen::MatrixXd& force_map() const { return F_; }     // contact_rows x na
  const Eigen::MatrixXd& Lambda() const { return Lambda_; }   // (J_S A^-1 J_S^T)^+

  // qdd = qdd_0 + B tau and f = f_0 + F tau, into preallocated vectors.
  void acceleration(const Eigen::Ref<const Eigen::VectorXd>& tau, Eigen::Ref<Eigen::VectorXd> qdd) const;
  void contact_force(const Eigen::Ref<const Eigen::VectorXd>& tau, Eigen::Ref<Eigen::VectorXd> f) const;

private:
  int nv_, na_, nc_;
  int rank_ = 0;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::MatrixXd Y_;        // A^-1 J_S^T
  Eigen::MatrixXd AinvST_;   // A^-1 S^T
  Eigen::VectorXd Ainv_b_;   // A^-1 b
  Eigen::MatrixXd M_;        // J_S A^-1 J_S^T
  // Its eigen-decomposition (M is symmetric PSD, of a fixed size: sized once here).
  SymmetricEigen eig_;
  Eigen::MatrixXd Lambda_;
  Eigen::VectorXd c_;        // J_S A^-1 b - a_S
  Eigen::MatrixXd B_, F_, Phi_;
  Eigen::VectorXd qdd0_, f0_;
};

}  // namespace sotvsa::sot
