#include "dynamics/math/kinematics.hpp"

#include "dynamics/math/joint.hpp"

namespace sotvsa::dynamics {

using detail::joint_motion;

void forward_kinematics(const Model& model, Data& data, const ConstVec& q) {
  detail::joint_sincos(model, q.data(), data);
  for (int i = 1; i < model.nbodies(); ++i) detail::update_placement(model, data, i, q.data());
}

void forward_kinematics(const Model& model, Data& data, const ConstVec& q,
                        const ConstVec& v) {
  detail::joint_sincos(model, q.data(), data);
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies[i];
    detail::update_placement(model, data, i, q.data());
    const Transform& X = data.liMi[i];
    data.v[i] = joint_motion(b, v.data() + b.idx_v);
    if (b.parent != 0) data.v[i] += X.act_inv(data.v[b.parent]);
  }
}

void forward_kinematics(const Model& model, Data& data, const ConstVec& q,
                        const ConstVec& v, const ConstVec& a) {
  detail::joint_sincos(model, q.data(), data);
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies[i];
    detail::update_placement(model, data, i, q.data());
    const Transform& X = data.liMi[i];
    const Motion vj = joint_motion(b, v.data() + b.idx_v);
    data.v[i] = vj;
    data.a[i] = joint_motion(b, a.data() + b.idx_v);
    if (b.parent != 0) {
      data.v[i] += X.act_inv(data.v[b.parent]);
      data.a[i] += X.act_inv(data.a[b.parent]) + data.v[i].cross(vj);
    }
  }
}

void update_frame_placements(const Model& model, Data& data) {
  for (int k = 0; k < model.nframes(); ++k) {
    const Frame& f = model.frames[k];
    data.oMf[k] = data.oMi[f.body] * f.placement;
  }
}

const Transform& update_frame_placement(const Model& model, Data& data, int frame) {
  const Frame& f = model.frames[frame];
  return data.oMf[frame] = data.oMi[f.body] * f.placement;
}

namespace {
// A body-frame motion seen at a frame: in frame axes, or at the frame origin in world axes.
Motion to_frame(const Model& model, const Data& data, int frame, const Motion& m,
                ReferenceFrame ref) {
  const Frame& f = model.frames[frame];
  const Motion local = f.placement.act_inv(m);
  if (ref == ReferenceFrame::local) return local;
  const Matrix3 oRf = data.oMi[f.body].R * f.placement.R;
  return {oRf * local.lin, oRf * local.ang};
}
}  // namespace

Motion frame_velocity(const Model& model, const Data& data, int frame, ReferenceFrame ref) {
  return to_frame(model, data, frame, data.v[model.frames[frame].body], ref);
}

Motion frame_classical_acceleration(const Model& model, const Data& data, int frame,
                                    ReferenceFrame ref) {
  const Frame& f = model.frames[frame];
  const Motion vf = f.placement.act_inv(data.v[f.body]);
  Motion af = f.placement.act_inv(data.a[f.body]);
  af.lin += vf.ang.cross(vf.lin);
  if (ref == ReferenceFrame::local) return af;
  const Matrix3 oRf = data.oMi[f.body].R * f.placement.R;
  return {oRf * af.lin, oRf * af.ang};
}

}  // namespace sotvsa::dynamics
