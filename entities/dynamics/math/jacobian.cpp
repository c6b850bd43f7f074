#include "dynamics/math/jacobian.hpp"

#include "dynamics/math/joint.hpp"

namespace sotvsa::dynamics {

const Matrix6x& compute_joint_jacobians(const Model& model, Data& data, const ConstVec& q) {
  detail::joint_sincos(model, q.data(), data);
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies[i];
    detail::update_placement(model, data, i, q.data());
    detail::world_motion_subspace(b, data.oMi[i], data.J);
  }
  return data.J;
}

namespace {
// Moves the world-spatial columns of the frame's supporting dofs into J.
void copy_frame_columns(const Model& model, Data& data, int frame, ReferenceFrame ref,
                        MatrixRef& J) {
  const Frame& f = model.frames[frame];
  const Transform& oMf = update_frame_placement(model, data, frame);
  J.setZero();
  for (const int k : model.support_dofs[f.body]) {
    const Motion s{data.J.col(k).head<3>(), data.J.col(k).tail<3>()};
    if (ref == ReferenceFrame::local) {
      const Motion m = oMf.act_inv(s);
      detail::set_column(J, k, m.lin, m.ang);
    } else {
      // Velocity of the frame origin: v_o + w x p.
      detail::set_column(J, k, s.lin + s.ang.cross(oMf.p), s.ang);
    }
  }
}
}  // namespace

void frame_jacobian(const Model& model, Data& data, int frame, ReferenceFrame ref,
                    MatrixRef J) {
  copy_frame_columns(model, data, frame, ref, J);
}

void compute_frame_jacobian(const Model& model, Data& data, const ConstVec& q, int frame,
                            ReferenceFrame ref, MatrixRef J) {
  forward_kinematics(model, data, q);
  const int body = model.frames[frame].body;
  // Supporting bodies only: walk up from the frame's body.
  for (int i = body; i > 0; i = model.bodies[i].parent)
    detail::world_motion_subspace(model.bodies[i], data.oMi[i], data.J);
  copy_frame_columns(model, data, frame, ref, J);
}

Motion frame_jacobian_drift(const Model& model, Data& data, const ConstVec& q,
                            const ConstVec& v, int frame, ReferenceFrame ref) {
  data.tmp.setZero();
  forward_kinematics(model, data, q, v, data.tmp);
  return frame_classical_acceleration(model, data, frame, ref);
}

}  // namespace sotvsa::dynamics
