// Random test systems for the whole-body solver (docs/wholebody.md sec. 10: na = 12,
// nv = 18, three support models) and dense references written independently of the
// solver: explicit inverses, N_S from its definition, KKT forward dynamics and a
// lexicographic least-squares cascade on stacked constraints.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/SVD>

#include <random>
#include <string>
#include <vector>

namespace sotvsa::sot::test {

using Eigen::MatrixXd;
using Eigen::VectorXd;

enum class Support { one_foot, two_feet, corner_points };
inline const char* name(Support s) {
  switch (s) {
    case Support::one_foot: return "one 6-D foot";
    case Support::two_feet: return "two 6-D feet";
    case Support::corner_points: return "one foot as 4 corner points";
  }
  return "?";
}
inline const std::vector<Support> kSupports{Support::one_foot, Support::two_feet, Support::corner_points};

// The random set a test runs over: for each support, kSeeds seeds (first_seed, first_seed
// + 1, ...) and kPerSeed draws of each, f(support, make(support, rng), rng) on every draw.
constexpr int kSeeds = 11, kPerSeed = 10;
template <class Make, class F>
void for_each_random(unsigned first_seed, Make&& make, F&& f) {
  for (Support s : kSupports)
    for (int seed = 0; seed < kSeeds; ++seed) {
      std::mt19937 rng(first_seed + static_cast<unsigned>(seed));
      for (int k = 0; k < kPerSeed; ++k) f(s, make(s, rng), rng);
    }
}

struct System {
  int nv = 18, na = 12;
  MatrixXd A;   // SPD
  VectorXd b;
  MatrixXd Js;  // support Jacobian
  VectorXd as;  // support drift
};

inline MatrixXd random_matrix(int r, int c, std::mt19937& rng, double scale = 1.0) {
  std::normal_distribution<double> n(0.0, scale);
  MatrixXd m(r, c);
  for (int j = 0; j < c; ++j)
    for (int i = 0; i < r; ++i) m(i, j) = n(rng);
  return m;
}
inline VectorXd random_vector(int n, std::mt19937& rng, double scale = 1.0) { return random_matrix(n, 1, rng, scale); }

// A foot as 4 corner points: point velocity = v + w x p = [I, -[p]x] (v; w), so 12 rows of
// rank 6; a consistent drift (in the range of the rows, as a rigid foot's is).
inline MatrixXd corner_map() {
  MatrixXd C(12, 6);
  const double px[4] = {0.1, 0.1, -0.1, -0.1}, py[4] = {0.05, -0.05, 0.05, -0.05};
  for (int k = 0; k < 4; ++k) {
    Eigen::Matrix3d P;
    const Eigen::Vector3d p(px[k], py[k], -0.1);
    P << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
    C.block<3, 3>(3 * k, 0).setIdentity();
    C.block<3, 3>(3 * k, 3) = -P;
  }
  return C;
}

inline System random_system(Support s, std::mt19937& rng, int nv = 18, int na = 12) {
  System sys;
  sys.nv = nv;
  sys.na = na;
  const MatrixXd R = random_matrix(nv, nv, rng);
  sys.A = R * R.transpose() / nv + 0.2 * MatrixXd::Identity(nv, nv);
  sys.b = random_vector(nv, rng, 5.0);
  switch (s) {
    case Support::one_foot:
      sys.Js = random_matrix(6, nv, rng);
      sys.as = random_vector(6, rng);
      break;
    case Support::two_feet:
      sys.Js = random_matrix(12, nv, rng);
      sys.as = random_vector(12, rng);
      break;
    case Support::corner_points: {
      const MatrixXd C = corner_map();
      sys.Js = C * random_matrix(6, nv, rng);
      sys.as = C * random_vector(6, rng);
      break;
    }
  }
  return sys;
}

inline MatrixXd selection(int nv, int na) {
  MatrixXd S = MatrixXd::Zero(na, nv);
  S.rightCols(na).setIdentity();
  return S;
}

inline MatrixXd pinv(const MatrixXd& M, double rel = 1e-10) {
  Eigen::CompleteOrthogonalDecomposition<MatrixXd> cod(M);
  cod.setThreshold(rel);
  return cod.pseudoInverse();
}

// The dense, textbook quantities of docs/wholebody.md sec. 1-2.
struct Dense {
  MatrixXd Ainv, Lambda, N, S, B, Phi;
  VectorXd bS, qdd0, f0;
  explicit Dense(const System& s) {
    Ainv = s.A.inverse();
    S = selection(s.nv, s.na);
    Lambda = pinv(s.Js * Ainv * s.Js.transpose());
    N = MatrixXd::Identity(s.nv, s.nv) - Ainv * s.Js.transpose() * Lambda * s.Js;
    bS = N.transpose() * s.b + s.Js.transpose() * Lambda * s.as;
    B = N * Ainv * S.transpose();
    Phi = S * B;
    qdd0 = -Ainv * s.b + Ainv * s.Js.transpose() * Lambda * (s.Js * Ainv * s.b - s.as);
    f0 = Lambda * (s.Js * Ainv * s.b - s.as);
  }
};

// Forward dynamics with the rigid-support constraint, by the KKT system
// [A -J'; J 0] (qdd; f) = (S' tau - b; -a), minimum-norm (f unique up to ker J').
struct Kkt {
  VectorXd qdd, f;
};
inline Kkt kkt_forward_dynamics(const MatrixXd& A, const VectorXd& b, const MatrixXd& Js, const VectorXd& as,
                                const VectorXd& tau) {
  const int nv = static_cast<int>(A.rows()), nc = static_cast<int>(Js.rows()), na = static_cast<int>(tau.size());
  MatrixXd K = MatrixXd::Zero(nv + nc, nv + nc);
  K.topLeftCorner(nv, nv) = A;
  K.topRightCorner(nv, nc) = -Js.transpose();
  K.bottomLeftCorner(nc, nv) = Js;
  VectorXd rhs(nv + nc);
  rhs.head(nv) = -b;
  rhs.head(nv).tail(na) += tau;
  rhs.tail(nc) = -as;
  Eigen::CompleteOrthogonalDecomposition<MatrixXd> cod(K);
  cod.setThreshold(1e-10);
  const VectorXd x = cod.solve(rhs);
  return {x.head(nv), x.tail(nc)};
}

// Lexicographic minimum-norm least squares, level by level on STACKED constraints (not a
// nested basis, unlike the solver): level i minimises |G_i tau - r_i| over the set where
// every higher level keeps its optimum C tau = C tau_{i-1}, C = [G_1; ...; G_{i-1}], the
// minimum-norm tau among the minimisers. SVDs with an absolute threshold eps |G|.
inline VectorXd lexicographic_least_squares(const std::vector<MatrixXd>& G, const std::vector<VectorXd>& r,
                                            double eps = 1e-8) {
  const int na = static_cast<int>(G.front().cols());
  VectorXd tau = VectorXd::Zero(na);
  MatrixXd C(0, na);
  double gmax = 0;
  for (const auto& g : G) gmax = std::max(gmax, g.norm());
  for (std::size_t i = 0; i < G.size(); ++i) {
    // N: an orthonormal basis of ker C
    MatrixXd N;
    VectorXd base;
    if (C.rows() == 0) {
      N = MatrixXd::Identity(na, na);
      base = VectorXd::Zero(na);
    } else {
      Eigen::JacobiSVD<MatrixXd> svd(C, Eigen::ComputeFullV | Eigen::ComputeFullU);
      svd.setThreshold(eps * gmax / svd.singularValues()(0));
      const int rank = static_cast<int>(svd.rank());
      N = svd.matrixV().rightCols(na - rank);
      base = svd.solve(C * tau);  // min-norm point of {C x = C tau}
    }
    if (N.cols() > 0) {
      const MatrixXd X = G[i] * N;
      Eigen::JacobiSVD<MatrixXd> svd(X, Eigen::ComputeThinU | Eigen::ComputeThinV);
      const double smax = svd.singularValues().size() ? svd.singularValues()(0) : 0.0;
      if (smax > eps * G[i].norm()) {
        svd.setThreshold(eps * G[i].norm() / smax);
        tau = base + N * svd.solve(r[i] - G[i] * base);
      } else {
        tau = base;
      }
    } else {
      tau = base;
    }
    MatrixXd C2(C.rows() + G[i].rows(), na);
    C2 << C, G[i];
    C = C2;
  }
  return tau;
}

}  // namespace sotvsa::sot::test
