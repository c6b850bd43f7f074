// The rigid-body dynamics library in one include, and a map of it.
//
// What it is: forward kinematics, Jacobians and the classical dynamics algorithms of a
// kinematic tree with an optional free-flying root (a humanoid), on Eigen, with URDF models
// through urdfdom. No kernel, Lua or LCM dependency; no heap allocation and no exception
// after the model is loaded.
//
// The one idea: a constant Model (model.hpp), built once, and a preallocated Data
// (data.hpp) that every algorithm writes into. A typical whole-body tick:
//
//   Model model = load_urdf("scripts/models/hrp2_vsa.urdf");     // throws UrdfError
//   Data data(model);                                            // all allocation here
//   const int sole = model.frame_id("r_sole");
//   ...
//   crba(model, data, q);                        // data.M   (also oMi, J)
//   nonlinear_effects(model, data, q, v);        // data.nle
//   update_frame_placements(model, data);        // data.oMf (uses oMi from crba)
//   frame_jacobian(model, data, sole, ReferenceFrame::local_world_aligned, J);  // uses J
//   Motion drift = frame_jacobian_drift(model, data, q, v, sole,
//                                       ReferenceFrame::local_world_aligned);
//   jacobian_center_of_mass(model, data, q);     // data.com, data.Jcom
//   centroidal_momentum_matrix(model, data, q, v);   // data.Ag, data.hg
//
// Numbering, the loader's policy for odd inertias and the armature are summarised in
// entities/dynamics/README.md.
//
// Where things are (one algorithm per file, its equations in the header):
//   spatial.hpp         Motion, Force, Transform, Inertia: the spatial algebra
//   model.hpp, data.hpp conventions (frames, free-flyer q and v, joint index map,
//                       armature), the two structures
//   urdf.hpp            load_urdf, load_urdf_string (UrdfOptions), load_urdf_posture;
//                       what is checked, kept, warned about
//   configuration.hpp   integrate, difference, neutral, random_configuration, clamp
//   kinematics.hpp      forward_kinematics, frame placements, velocities, accelerations
//   jacobian.hpp        compute_joint_jacobians, frame_jacobian, frame_jacobian_drift
//   rnea.hpp            rnea, nonlinear_effects, generalized_gravity
//   crba.hpp            crba (M)
//   cholesky.hpp        sparse M = L'DL factorisation, M^-1 x, M x
//   aba.hpp             aba, forward_dynamics_cholesky
//   center_of_mass.hpp  center_of_mass (+ velocity, acceleration), jacobian, drift
//   centroidal.hpp      centroidal momentum matrix Ag, momentum, its rate and drift
//   energy.hpp          kinetic and potential energy
//   sincos.hpp, joint.hpp  internals: fast sin/cos, the joint kinds
#pragma once

#include "dynamics/math/aba.hpp"
#include "dynamics/math/center_of_mass.hpp"
#include "dynamics/math/centroidal.hpp"
#include "dynamics/math/cholesky.hpp"
#include "dynamics/math/configuration.hpp"
#include "dynamics/math/crba.hpp"
#include "dynamics/math/data.hpp"
#include "dynamics/math/energy.hpp"
#include "dynamics/math/jacobian.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/model.hpp"
#include "dynamics/math/rnea.hpp"
#include "dynamics/math/spatial.hpp"
#include "dynamics/math/urdf.hpp"
