// Building a Model from a URDF file (with urdfdom for the values).
//
// One idea: the URDF tree is walked once, depth first from the root, joints in file
// order; movable joints (revolute, continuous, prismatic) make bodies, fixed joints merge
// their child link (inertia and all) into the parent body and keep it as a Frame. Each
// body frame is rotated so that its joint axis is z (see model.hpp); every URDF link stays
// reachable by name as a frame.
//
// What the loader checks, and the message it gives (UrdfError, at load time only):
//  - a missing or unreadable file; a file that is not XML or whose root element is not
//    <robot>; a robot with no link;
//  - structure: a joint naming an undefined link, a link that is the child of two joints,
//    no root link (every link is a child: the joints form a loop), several root links,
//    links unreachable from the root (a loop); unsupported joint types (floating, planar);
//    a zero joint axis;
//  - inertias (each message names the link): negative mass, rotational inertia not
//    positive semi-definite, principal moments violating the triangle inequality
//    (I1 + I2 >= I3), all with a relative tolerance of 1e-6 of the trace.
// Policy for placeholders: a link whose mass is below 1e-4 kg AND whose inertia is
// non-physical (like iCub's base_link: 1e-6 kg with all six inertia entries 1e-6, which
// violates the triangle inequality) is a placeholder, not a body: its inertia is set to
// zero and its name recorded in Model::dropped_inertias. A physical point mass (zero
// rotational inertia, as iCub's head) is accepted as given.
// Continuous joints are revolute joints with q the angle (nq = 1) and no position limits.
// For a fixed root, the root link and the links fixed to it are merged into the world
// (body 0): they do not move, so their inertia does not count in the model's mass.
#pragma once

#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "dynamics/math/model.hpp"

namespace sotvsa::dynamics {

enum class RootJoint { fixed, free_flyer };

class UrdfError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// Loads a URDF file. Throws UrdfError with a readable message.
Model load_urdf(const std::string& path, RootJoint root = RootJoint::free_flyer);

// Same from a string; `source` names it in the messages.
Model load_urdf_string(const std::string& xml, RootJoint root = RootJoint::free_flyer,
                       const std::string& source = "<urdf string>");

// A named posture stored in a URDF as the sot-vsa extension element (other URDF readers
// ignore it):
//   <sotvsa_posture name="half_sitting" root_xyz="0 0 0.648702">
//     <joint name="r_knee" value="0.872665"/> ...
//   </sotvsa_posture>
// Returns q (size model.nq): listed joints set, others 0, the free flyer (if any) at
// root_xyz with the identity rotation. Throws UrdfError if the file, the posture or a
// joint is missing, or a value is outside the joint's limits.
Eigen::VectorXd load_urdf_posture(const std::string& path, const Model& model,
                                  const std::string& posture);

}  // namespace sotvsa::dynamics
