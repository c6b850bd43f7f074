// The HRP-2-sized model (scripts/models/hrp2_vsa.urdf) standing in half-sitting on both
// feet, with the whole-body quantities the sot tests need, computed by the dynamics
// library: M, b, the stacked 6-D sole Jacobians and drifts (world-aligned, linear first),
// the CoM Jacobian and drift, the chest's angular Jacobian and drift, and a posture task.
#pragma once

#include "dynamics/math/dynamics.hpp"
#include "sot/math/task_reference.hpp"
#include "sot/math/whole_body_inverse_dynamics.hpp"

#include <Eigen/Core>

#include <string>

namespace sotvsa::sot::test {

inline std::string hrp2_path() { return SOTVSA_SOURCE_DIR "/scripts/models/hrp2_vsa.urdf"; }

struct Hrp2Standing {
  dynamics::Model model = dynamics::load_urdf(hrp2_path());
  dynamics::Data data{model};
  int nv = model.nv, na = model.nv - 6;
  int r_sole = model.frame_id("r_sole"), l_sole = model.frame_id("l_sole"), chest = model.frame_id("chest");
  Eigen::VectorXd q_ref = dynamics::load_urdf_posture(hrp2_path(), model, "half_sitting");
  Eigen::VectorXd q = q_ref, v = Eigen::VectorXd::Zero(nv);
  Eigen::MatrixXd M, Js{12, nv}, Jframe{6, nv}, Jcom{3, nv}, Jchest{3, nv}, Jposture;
  Eigen::VectorXd b, as{12}, com_drift{3}, chest_drift{3};
  Eigen::Matrix3d R_chest;

  Hrp2Standing() {
    Jposture = Eigen::MatrixXd::Zero(na, nv);
    Jposture.rightCols(na).setIdentity();
  }

  // Everything at (q, v).
  void update() {
    using dynamics::ReferenceFrame;
    M = dynamics::crba(model, data, q);
    b = dynamics::nonlinear_effects(model, data, q, v);
    dynamics::compute_joint_jacobians(model, data, q);
    dynamics::frame_jacobian(model, data, r_sole, ReferenceFrame::local_world_aligned, Jframe);
    Js.topRows(6) = Jframe;
    dynamics::frame_jacobian(model, data, l_sole, ReferenceFrame::local_world_aligned, Jframe);
    Js.bottomRows(6) = Jframe;
    dynamics::frame_jacobian(model, data, chest, ReferenceFrame::local_world_aligned, Jframe);
    Jchest = Jframe.bottomRows(3);
    R_chest = data.oMf[static_cast<std::size_t>(chest)].R;
    auto drift = [&](int frame) {
      const dynamics::Motion a = dynamics::frame_jacobian_drift(model, data, q, v, frame, ReferenceFrame::local_world_aligned);
      Eigen::Matrix<double, 6, 1> d;
      d << a.lin, a.ang;
      return d;
    };
    as.head(6) = drift(r_sole);
    as.tail(6) = drift(l_sole);
    chest_drift = drift(chest).tail(3);
    Jcom = dynamics::jacobian_center_of_mass(model, data, q);
    com_drift = dynamics::center_of_mass_drift(model, data, q, v);
  }

  // Three levels: CoM acceleration, chest orientation (PD to R_ref), posture (PD to
  // half-sitting), written into a solver made with task sizes {3, 3, na}.
  void fill_tasks(WholeBodyInverseDynamics& id, const Eigen::Vector3d& com_dd, const Eigen::Matrix3d& R_ref) const {
    id.task(0).J = Jcom;
    id.task(0).drift = com_drift;
    id.task(0).ddx_ref = com_dd;
    id.task(1).J = Jchest;
    id.task(1).drift = chest_drift;
    // As a controller computes them, in storage of the right sizes (no temporaries: the
    // allocation tests count this too).
    const Eigen::Vector3d w = Jchest * v, zero3 = Eigen::Vector3d::Zero();
    const Eigen::Vector3d chest_error = orientation_error(R_ref, R_chest);
    pd_acceleration(zero3, chest_error, zero3, w, 100.0, 20.0, id.task(1).ddx_ref);
    id.task(2).J = Jposture;
    id.task(2).drift.setZero();
    zeros_na_.setZero(na);
    posture_error_ = q_ref.tail(na);
    posture_error_ -= q.tail(na);
    pd_acceleration(zeros_na_, posture_error_, zeros_na_, v.tail(na), 25.0, 10.0, id.task(2).ddx_ref);
  }
  mutable Eigen::VectorXd zeros_na_, posture_error_;  // fill_tasks' scratch
};

}  // namespace sotvsa::sot::test
