// One-sided (Hestenes) Jacobi SVD that works in place on blocks of preallocated buffers.
//
// What it is for: every level of the task hierarchy needs the singular values and a full
// set of right singular vectors of X = G_i Z (m_i x n_z), and n_z (the freedom left by the
// higher levels) changes whenever a higher task gains or loses rank. Eigen's JacobiSVD and
// BDCSVD own storage sized to their matrix and reallocate when that size changes; the
// per-tick solve must allocate nothing, so this one writes only into the blocks it is given.
//
// The one idea: rotate pairs of columns of X until all columns are mutually orthogonal.
// The product of the rotations is an orthogonal V (n x n) with X V = [u_1 s_1, ..., u_n s_n]:
// the column norms of X V are the singular values (unsorted, n of them, the surplus ones
// zero) and the columns of V whose X V column is (numerically) zero span ker X. It is also
// the most accurate SVD for small dense matrices (Demmel and Veselic 1992).
#pragma once

#include <Eigen/Core>

namespace sotvsa::sot {

// On entry XV holds X (m x n) and V is n x n (overwritten). On return XV = X V, V is
// orthogonal and sigma(k) = |XV.col(k)| (size n). Returns the number of sweeps made
// (max_sweeps when it did not converge, which double precision never needs for n <= 100).
// Allocates nothing, throws nothing.
int one_sided_jacobi_svd(Eigen::Ref<Eigen::MatrixXd> XV, Eigen::Ref<Eigen::MatrixXd> V,
                         Eigen::Ref<Eigen::VectorXd> sigma, int max_sweeps = 60);

}  // namespace sotvsa::sot
