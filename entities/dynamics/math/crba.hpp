// The joint-space inertia matrix M(q) by the composite-rigid-body algorithm (Featherstone
// 2008, Table 6.2), in the world frame.
//
// One idea: M_jk = S_j' Ic_k S_k for j an ancestor (or the same) of k, where Ic_k is the
// inertia of the whole subtree of k's body, taken as one rigid body. With every quantity in
// the world frame, the composite inertias just add up the tree and each entry is a single
// 6-vector dot product: no transform is carried up the tree for each column.
//   oI_i   = oMi I_i                                  (body inertia in world)
//   oIc_i  = oI_i + sum over children c of oIc_c      (backward pass)
//   F_k    = oIc_k oS_k,     M_jk = M_kj = oS_j' F_k  for every dof j supporting k
// Entries between dofs of different branches are zero and never written. The armature
// (rotor inertia, model.hpp) adds to the diagonal: M_kk += armature_k.
#pragma once

#include "dynamics/math/data.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/model.hpp"

namespace sotvsa::dynamics {

// M(q) + diag(model.armature) into data.M (both triangles). Also writes data.liMi, data.oMi, data.J (world motion
// subspaces), data.oYcrb (composite inertias, world) and its scratch data.Fcrb. Returns data.M.
const Eigen::MatrixXd& crba(const Model& model, Data& data, const ConstVec& q);

}  // namespace sotvsa::dynamics
