#include "dynamics/math/data.hpp"

namespace sotvsa::dynamics {

Data::Data(const Model& model) {
  const auto nb = static_cast<std::size_t>(model.nbodies());
  const int nv = model.nv;
  sin_q.assign(nb, 0.0);
  cos_q.assign(nb, 1.0);
  joint_angle.assign(nb, 0.0);
  liMi.assign(nb, Transform::identity());
  oMi.assign(nb, Transform::identity());
  v.assign(nb, Motion::zero());
  a.assign(nb, Motion::zero());
  a_gf.assign(nb, Motion::zero());
  f.assign(nb, Force::zero());
  oYcrb.assign(nb, Inertia::zero());
  c_bias.assign(nb, Motion::zero());
  Yaba.assign(nb, Matrix6::Zero());
  pa.assign(nb, Force::zero());
  U.assign(nb, Vector6::Zero());
  Dinv.assign(nb, 0.0);
  u.assign(nb, 0.0);
  com_sub.assign(nb, Vector3::Zero());
  mass_sub.assign(nb, 0.0);
  oMf.assign(static_cast<std::size_t>(model.nframes()), Transform::identity());
  J = Matrix6x::Zero(6, nv);
  dJ = Matrix6x::Zero(6, nv);
  M = Eigen::MatrixXd::Zero(nv, nv);
  Fcrb = Matrix6x::Zero(6, nv);
  L.setZero(nv, nv);
  D = Eigen::VectorXd::Zero(nv);
  tau = Eigen::VectorXd::Zero(nv);
  nle = Eigen::VectorXd::Zero(nv);
  g = Eigen::VectorXd::Zero(nv);
  ddq = Eigen::VectorXd::Zero(nv);
  tmp = Eigen::VectorXd::Zero(nv);
  Jcom = Matrix3x::Zero(3, nv);
  Ag = Matrix6x::Zero(6, nv);
  mass = model.total_mass;
}

}  // namespace sotvsa::dynamics
