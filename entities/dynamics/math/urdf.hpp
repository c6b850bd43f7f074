// Building a Model from a URDF file (with urdfdom for the values).
//
// One idea: the URDF tree is walked once, depth first from the root; movable joints
// (revolute, continuous, prismatic) make bodies, fixed joints merge their child link
// (inertia and all) into the parent body and keep it as a Frame. Each body frame is rotated
// so that its joint axis is z (see model.hpp); every URDF link stays reachable by name as a
// frame.
//
// Numbering. Bodies, q and v follow that depth-first walk; the joints under one link
// (sibling subtrees) are taken in file order (SiblingOrder::file, the default) or by joint
// name (SiblingOrder::joint_name: the order of urdfdom's tree, hence of Pinocchio's URDF
// parser). A whole subtree is numbered before its next sibling. Model::joint_indices() and
// Model::joint_index() give the name -> (q index, v index) map for exchanging data with a
// tool that numbers otherwise.
//
// What the loader checks, and the message it gives (UrdfError, at load time only):
//  - a missing or unreadable file; a file that is not XML or whose root element is not
//    <robot>; a robot with no link;
//  - structure: a joint naming an undefined link, a link that is the child of two joints,
//    no root link (every link is a child: the joints form a loop), several root links,
//    links unreachable from the root (a loop); unsupported joint types (floating, planar);
//    a zero joint axis;
//  - inertias (each message names the link): a non-finite or negative mass, a rotational
//    inertia that is not positive semi-definite (relative tolerance 1e-6 of the trace).
//    These would make M indefinite: no algorithm is well-defined on them. (Exception: a
//    link of negligible mass, < 1e-4 kg, with a non-PSD inertia is a broken placeholder:
//    its inertia is set to zero, recorded in Model::dropped_inertias and named in a
//    warning; strict_inertia refuses it.)
// Inertias are otherwise kept exactly as the file gives them (as Pinocchio and urdfdom do):
//  - principal moments that violate the triangle inequality (I1 + I2 < I3 beyond the same
//    tolerance; no rigid body has them, but every algorithm only needs a positive
//    semi-definite inertia) load with ONE warning per file naming every such link and by
//    how much, also recorded in Model::nonphysical_inertias. UrdfOptions::strict_inertia
//    refuses such a file instead, naming every such link.
//  - a placeholder (a link of 1e-6 kg with every inertia entry 1e-6, as iCub's base_link)
//    is kept too: it is one of those links, named by that warning. (The loader used to
//    drop such inertias silently, which moved RNEA, M and g by ~3e-8 relative against
//    Pinocchio; keeping them never makes M less regular than dropping them did.)
//  - a point mass (zero rotational inertia, as iCub's head) is accepted without a word.
// Continuous joints are revolute joints with q the angle (nq = 1) and no position limits.
// For a fixed root, the root link and the links fixed to it are merged into the world
// (body 0): they do not move, so their inertia does not count in the model's mass.
// Rotor inertia (armature, model.hpp): plain URDF has none, so joints load with armature 0
// unless a <transmission> gives one in Drake's extension,
//   <transmission name="t"><joint name="elbow"/><actuator name="m">
//     <drake:rotor_inertia value="1e-4"/><drake:gear_ratio value="100"/></actuator></transmission>
// which sets the joint's armature to rotor_inertia * gear_ratio^2 (the ratio defaults to 1;
// checked: a known movable joint, one such transmission per joint, values >= 0).
// Transmissions without drake:rotor_inertia (ROS control's) are ignored. After the load,
// Model::set_armature changes it.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "dynamics/math/model.hpp"

namespace sotvsa::dynamics {

enum class RootJoint { fixed, free_flyer };

// How the joints under one link are numbered (see the header comment).
enum class SiblingOrder {
  file,        // in the order the <joint> elements appear in the file
  joint_name,  // by joint name (byte-wise string order), as urdfdom's tree and Pinocchio
};

struct UrdfOptions {
  RootJoint root = RootJoint::free_flyer;
  // Refuse (UrdfError naming every such link) inertias that violate the triangle
  // inequality, instead of loading them with a warning.
  bool strict_inertia = false;
  SiblingOrder sibling_order = SiblingOrder::file;
  // Receives the load's warnings (each a full sentence naming the file), at most one per
  // kind and file. Empty: they go to stderr, prefixed "warning: ". They are also kept in
  // Model::load_warnings either way.
  std::function<void(const std::string&)> warn;
};

class UrdfError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// Loads a URDF file. Throws UrdfError with a readable message.
Model load_urdf(const std::string& path, const UrdfOptions& options);
Model load_urdf(const std::string& path, RootJoint root = RootJoint::free_flyer);

// Same from a string; `source` names it in the messages.
Model load_urdf_string(const std::string& xml, const UrdfOptions& options,
                       const std::string& source = "<urdf string>");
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
