#include "dynamics/math/center_of_mass.hpp"

#include "dynamics/math/joint.hpp"

namespace sotvsa::dynamics {

const Vector3& center_of_mass(const Model& model, Data& data, const ConstVec& q) {
  forward_kinematics(model, data, q);
  Vector3 h = Vector3::Zero();
  for (int i = 1; i < model.nbodies(); ++i) {
    const Inertia& I = model.bodies[i].inertia;
    h += data.oMi[i].R * I.h + I.m * data.oMi[i].p;
  }
  data.com = h / model.total_mass;
  return data.com;
}

const Vector3& center_of_mass(const Model& model, Data& data, const ConstVec& q,
                              const ConstVec& v, const ConstVec& a) {
  forward_kinematics(model, data, q, v, a);
  Vector3 h = Vector3::Zero(), hv = Vector3::Zero(), ha = Vector3::Zero();
  for (int i = 1; i < model.nbodies(); ++i) {
    const Inertia& I = model.bodies[i].inertia;
    const Transform& X = data.oMi[i];
    const Motion& vi = data.v[i];
    const Motion& ai = data.a[i];
    // m times the velocity and classical acceleration of the body CoM, in body axes.
    const Vector3 mv = I.m * vi.lin + vi.ang.cross(I.h);
    const Vector3 ma = I.m * ai.lin + ai.ang.cross(I.h) + vi.ang.cross(mv);
    h += X.R * I.h + I.m * X.p;
    hv += X.R * mv;
    ha += X.R * ma;
  }
  const double inv_m = 1.0 / model.total_mass;
  data.com = h * inv_m;
  data.vcom = hv * inv_m;
  data.acom = ha * inv_m;
  return data.com;
}

const Matrix3x& jacobian_center_of_mass(const Model& model, Data& data, const ConstVec& q) {
  const int nb = model.nbodies();
  detail::joint_sincos(model, q.data(), data);
  for (int i = 1; i < nb; ++i) {
    const Body& b = model.bodies[i];
    detail::update_placement(model, data, i, q.data());
    data.com_sub[i] = data.oMi[i].R * b.inertia.h + b.inertia.m * data.oMi[i].p;
    data.mass_sub[i] = b.inertia.m;
  }
  const double inv_m = 1.0 / model.total_mass;
  for (int i = nb - 1; i >= 1; --i) {
    const Body& b = model.bodies[i];
    // com_sub holds the subtree's first moment here (divided at the end).
    const Vector3& hs = data.com_sub[i];
    const double ms = data.mass_sub[i];
    const Transform& X = data.oMi[i];
    switch (b.type) {
      case JointType::revolute: {
        // oS = (p x z, z): m_sub (p x z) + z x h_sub = z x (h_sub - m_sub p).
        const Vector3 z = X.R.col(2);
        data.Jcom.col(b.idx_v) = inv_m * z.cross(hs - ms * X.p);
        break;
      }
      case JointType::prismatic:
        data.Jcom.col(b.idx_v) = (ms * inv_m) * X.R.col(2);
        break;
      case JointType::free_flyer: {
        const Vector3 r = hs - ms * X.p;
        for (int k = 0; k < 3; ++k) {
          data.Jcom.col(b.idx_v + k) = (ms * inv_m) * X.R.col(k);
          data.Jcom.col(b.idx_v + 3 + k) = inv_m * X.R.col(k).cross(r);
        }
        break;
      }
      case JointType::root: break;
    }
    if (b.parent != 0) {
      data.com_sub[b.parent] += hs;
      data.mass_sub[b.parent] += ms;
    }
  }
  Vector3 h = Vector3::Zero();
  for (int i = 1; i < nb; ++i)
    if (model.bodies[i].parent == 0) h += data.com_sub[i];
  data.com = h * inv_m;
  // Subtree first moments -> subtree centres of mass.
  for (int i = 1; i < nb; ++i)
    if (data.mass_sub[i] > 0.0) data.com_sub[i] /= data.mass_sub[i];
  return data.Jcom;
}

const Vector3& center_of_mass_drift(const Model& model, Data& data, const ConstVec& q,
                                    const ConstVec& v) {
  data.tmp.setZero();
  center_of_mass(model, data, q, v, data.tmp);
  return data.acom;
}

}  // namespace sotvsa::dynamics
