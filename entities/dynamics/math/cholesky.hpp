// Sparse factorisation of the joint-space inertia matrix, M = L' D L, and solves with it
// (Featherstone 2008, sec. 6.5, the LTDL factorisation; Featherstone, "Efficient
// factorization of the joint-space inertia matrix for branched kinematic trees", IJRR 2005).
//
// One idea: in a kinematic tree M_ij is zero unless one of dofs i, j supports the other.
// Eliminating from the leaves up (the reverse of the usual Cholesky order) creates no
// fill-in: L has the sparsity of M's lower triangle, and each step only touches the
// ancestors of the eliminated dof (the parent_dof chain). Cost ~ sum of squared depths
// instead of nv^3 / 6.
//   for k = nv-1 .. 0:              for i = parent(k), parent(parent(k)), ...:
//     a = H_ki / H_kk;   H_ij -= a H_kj  for j = i, parent(i), ...;   H_ki = a
// gives D = diag(H), L = unit lower with the below-diagonal H entries.
#pragma once

#include <Eigen/Core>

#include "dynamics/math/data.hpp"
#include "dynamics/math/model.hpp"

namespace sotvsa::dynamics {

// Factorises data.M (from crba) into data.L, data.D. Returns false (and leaves a
// partial factor) if a pivot is not positive: M not positive definite.
bool factorize_mass_matrix(const Model& model, Data& data);

// x <- M^-1 x using data.L, data.D (after factorize_mass_matrix).
void solve_mass_matrix(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> x);

// X <- M^-1 X column by column.
void solve_mass_matrix_columns(const Model& model, const Data& data, Eigen::Ref<Eigen::MatrixXd> X);

// y = M x using the factor (y and x distinct): a check of the factor, and M x without M.
void multiply_mass_matrix(const Model& model, const Data& data, const Eigen::Ref<const Eigen::VectorXd>& x,
                          Eigen::Ref<Eigen::VectorXd> y);

}  // namespace sotvsa::dynamics
