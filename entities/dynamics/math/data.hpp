// The workspace of the algorithms for one Model: every buffer any algorithm writes,
// allocated once in the constructor.
//
// One idea: algorithms are free functions f(model, data, inputs...) that write their
// results into Data and allocate nothing, throw nothing. Results stay in Data until the
// next call that writes them (e.g. forward_kinematics fills oMi; frame_jacobian reads it),
// so a caller can share one kinematics pass among several queries. Each function's header
// says what it reads and what it writes.
//
// Frames of reference: per-body quantities (v, a, f) are in the body frame; `J`, `oYcrb`
// and `Ag` are in the world frame (spatial vectors at the world origin); oMi and oMf are
// placements in the world.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "dynamics/math/model.hpp"
#include "dynamics/math/spatial.hpp"

namespace sotvsa::dynamics {

using Matrix6x = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Matrix3x = Eigen::Matrix<double, 3, Eigen::Dynamic>;

struct Data {
  explicit Data(const Model& model);

  // --- per body (index as Model::bodies) ---
  std::vector<double> sin_q, cos_q;  // of each revolute joint's angle
  std::vector<double> joint_angle;   // scratch of joint_sincos: q of each revolute joint, else 0
  std::vector<Transform> liMi;  // parentMbody(q)
  std::vector<Transform> oMi;   // worldMbody(q)
  std::vector<Motion> v;        // spatial velocity, body frame
  std::vector<Motion> a;        // spatial acceleration, body frame (gravity not included)
  std::vector<Motion> a_gf;     // spatial acceleration plus the fictitious -gravity (RNEA, ABA)
  std::vector<Force> f;         // RNEA: force transmitted by each joint, body frame
  std::vector<Inertia> oYcrb;   // composite inertia of each subtree, world frame
  std::vector<Motion> c_bias;   // ABA: velocity-product acceleration v_i x (S_i qd_i)
  std::vector<Matrix6> Yaba;    // ABA: articulated-body inertias, body frame
  std::vector<Force> pa;        // ABA: bias forces, body frame
  std::vector<Vector6> U;       // ABA, 1-dof joints: Yaba * S
  std::vector<double> Dinv;     // ABA, 1-dof joints: 1 / (S' U)
  std::vector<double> u;        // ABA, 1-dof joints: tau - S' pa
  std::vector<Vector3> com_sub; // centre of mass of each subtree, world frame
  std::vector<double> mass_sub; // mass of each subtree

  // --- per frame ---
  std::vector<Transform> oMf;   // worldMframe, after update_frame_placements

  // --- per dof ---
  Matrix6x J;                   // world-frame motion subspace, column per dof
  Matrix6x dJ;                  // its time derivative (frame drift helpers)
  Eigen::MatrixXd M;            // joint-space inertia, symmetric (both triangles filled)
  Matrix6x Fcrb;                // CRBA's scratch: F_k = oIc_k oS_k (world), column per dof
  // LTDL factor of M: unit lower, below-diagonal entries (row-major: the factorisation
  // walks rows along ancestor chains, mostly consecutive indices).
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> L;
  Eigen::VectorXd D;            //   and diagonal, M = L' diag(D) L
  Eigen::VectorXd tau;          // RNEA output
  Eigen::VectorXd nle;          // b(q, v) = C(q, v) v + g(q)
  Eigen::VectorXd g;            // g(q)
  Eigen::VectorXd ddq;          // forward dynamics output
  Eigen::VectorXd tmp;          // scratch, nv

  // --- centre of mass and momentum (world frame) ---
  double mass = 0.0;
  Vector3 com = Vector3::Zero();
  Vector3 vcom = Vector3::Zero();
  Vector3 acom = Vector3::Zero();   // with the given acceleration (drift when ddq = 0)
  Matrix3x Jcom;                    // 3 x nv
  Matrix6x Ag;                      // centroidal momentum matrix, 6 x nv (linear; angular)
  Force hg;                         // centroidal momentum, about the centre of mass
  Force dhg;                        // its rate of change (Ag ddq + dAg v)
  double kinetic_energy = 0.0;
  double potential_energy = 0.0;
};

}  // namespace sotvsa::dynamics
