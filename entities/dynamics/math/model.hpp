// The constant description of a kinematic tree: bodies, joints, frames, limits.
//
// One idea: a Model is built once (from a URDF, or by hand in tests) and never changes;
// every algorithm reads it and writes into a separate, preallocated Data (data.hpp), so
// one Model can serve several Data (threads, simulators) and no algorithm allocates.
//
// Structure and conventions
//  - Bodies are numbered 0..nbodies-1 in depth-first order; body 0 is the fixed world
//    ("universe"), so parent[i] < i for every i >= 1 and the subtree of body i is the
//    contiguous range [i, subtree_end[i]).
//  - Each body i >= 1 is moved by one joint with respect to its parent: a free flyer
//    (only as the root, nq 7, nv 6), a revolute joint (URDF revolute and continuous: nq 1,
//    the angle) or a prismatic joint (nq 1). Fixed URDF joints do not become bodies: the
//    child link is merged into its parent body and kept as a Frame.
//  - Every revolute or prismatic joint turns or slides about the z axis of its body frame.
//    The loader rotates each body frame so that the URDF axis becomes z (the one idea
//    that makes the joint transform a cheap rotation about z); the URDF link frame is kept
//    as a Frame of the same name, so users never see the internal body frames.
//  - Free flyer: q = (x, y, z, qx, qy, qz, qw) (position of the root link frame in the
//    world, unit quaternion in x y z w order, as Pinocchio and Eigen's coeffs()); v = (v, w)
//    the root's spatial velocity in the root frame (linear first, then angular), i.e. the
//    linear velocity of the root origin and the angular velocity, both in root axes.
//  - Velocities, accelerations and torques are ordered as the bodies; the free flyer, if
//    any, is first (q[0..7), v[0..6)). A URDF's bodies are numbered depth first with
//    sibling subtrees in file order (or by joint name, as Pinocchio: see urdf.hpp);
//    joint_indices() maps each joint's name to its q and v slices.
//  - Armature (rotor inertia reflected to a dof): M(q) + diag(armature) is the inertia
//    every dynamics algorithm uses (see `armature` below).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "dynamics/math/spatial.hpp"

namespace sotvsa::dynamics {

enum class JointType { root, free_flyer, revolute, prismatic };

// One moving body and the joint that moves it with respect to its parent body.
struct Body {
  std::string name;         // the URDF link whose frame moves with this body
  std::string joint_name;   // the URDF joint (or "root_joint" for the free flyer)
  JointType type = JointType::root;
  int parent = -1;          // parent body; -1 only for body 0 (the world)
  int idx_q = 0, nq = 0;    // configuration slice q[idx_q, idx_q + nq)
  int idx_v = 0, nv = 0;    // velocity slice v[idx_v, idx_v + nv)
  // Joint frame at q = 0 in the parent body frame: parentMbody(q) = placement * joint(q).
  Transform placement;
  Inertia inertia;          // in this body's frame (merged fixed children included)
};

// A named frame rigidly attached to a body: URDF links (moving or merged), or frames a
// user adds (contact points).
struct Frame {
  std::string name;
  int body = 0;
  Transform placement;  // bodyMframe
};

// A link whose principal moments of inertia violate the triangle inequality (I1 + I2 <
// I3: no rigid body has them), loaded as the file gives it (see urdf.hpp).
struct NonPhysicalInertia {
  std::string link;
  Vector3 principal_moments = Vector3::Zero();  // ascending, kg m^2, about the CoM
  double shortfall = 0.0;  // (I3 - I1 - I2) / I3: how far I1 + I2 falls short of I3
};

// Where one joint's coordinates are in q and in v (0-based).
struct JointIndex {
  std::string name;  // the URDF joint's (or "root_joint" for the free flyer)
  int body = 0;      // the body it moves
  int idx_q = 0, nq = 0;
  int idx_v = 0, nv = 0;
};

enum class ReferenceFrame {
  local,                // the frame's own axes and origin
  local_world_aligned,  // the frame's origin, the world's axes
};

// The world's body and frame name.
inline constexpr const char* kWorldName = "universe";

class Model {
public:
  Model();  // the world alone (body 0 and its frame kWorldName)

  std::string name;
  int nq = 0;
  int nv = 0;
  bool has_free_flyer = false;
  std::vector<Body> bodies;          // [0] is the world
  std::vector<Frame> frames;
  std::vector<int> subtree_end;      // subtree of body i = [i, subtree_end[i])
  // Velocity-index tree: parent_dof[k] is the dof that supports dof k (-1 at the root).
  // The dofs of one body form a chain (the free flyer's 6 dofs are a dense block).
  std::vector<int> parent_dof;
  std::vector<int> dof_body;         // body moved by dof k
  // The ancestors of dof k (the parent_dof chain), ascending, as a flat list:
  // dof_ancestors[dof_ancestors_begin[k] .. dof_ancestors_begin[k + 1]). The ancestors of
  // an ancestor i of k are the entries of k's list before i: loops over a chain read an
  // array instead of chasing parent links (which costs a load latency per step).
  std::vector<int> dof_ancestors;
  std::vector<int> dof_ancestors_begin;
  // For each body, the dofs on its path to the root (ascending); the nonzero columns of
  // its Jacobian.
  std::vector<std::vector<int>> support_dofs;

  Eigen::VectorXd lower_position, upper_position;  // nq; +-inf where unlimited
  Eigen::VectorXd velocity_limit, effort_limit;    // nv; +inf where unknown
  Vector3 gravity{0.0, 0.0, -9.81};
  double total_mass = 0.0;  // of the moving bodies

  // Rotor inertia reflected to each dof (nv; kg m^2 for a revolute dof, kg for a prismatic
  // one), zero unless set: a geared motor of inertia Ir behind a ratio n adds n^2 Ir to
  // its dof. The dynamics use M(q) + diag(armature): crba (M), rnea (+ armature .* a), aba,
  // forward_dynamics_cholesky and kinetic_energy (+ 1/2 sum armature v^2); nle and g do
  // not change. This is the reflected-inertia model of Pinocchio (Model::armature) and
  // Drake (rotor_inertia * gear_ratio^2): the rotor's gyroscopic coupling to the link that
  // carries it is neglected, and the centre of mass and the centroidal momentum (bodies
  // only) do not include it. Set it with set_armature (checked) or write it directly.
  Eigen::VectorXd armature;

  // Links whose principal moments violate the triangle inequality, loaded as given (in
  // the order the loader met them), and the warnings of the load (urdf.hpp).
  std::vector<NonPhysicalInertia> nonphysical_inertias;
  std::vector<std::string> load_warnings;
  // Links of negligible mass (< 1e-4 kg) whose rotational inertia is not positive
  // semi-definite: their inertia is set to zero, and the load's warning names them
  // (urdf.hpp). Every other inertia is kept as the file gives it.
  std::vector<std::string> dropped_inertias;

  int nbodies() const { return static_cast<int>(bodies.size()); }
  int nframes() const { return static_cast<int>(frames.size()); }

  // Index of a frame or body by name; throws std::out_of_range naming it (configuration).
  int frame_id(const std::string& name) const;
  int body_id(const std::string& name) const;
  bool has_frame(const std::string& name) const;
  // Adds a frame at bodyMframe = parentframeMframe composed with the parent frame's
  // placement; returns its index. Configuration time only (Data built before it will not
  // know the new frame).
  int add_frame(const std::string& name, const std::string& parent_frame,
                const Transform& placement);

  // Appends a body moved by a joint of the given type (about / along z for revolute and
  // prismatic; free_flyer only as the first body, child of the world). Bodies must come in
  // depth-first order. Limits default to unlimited. Also adds a frame named after the
  // body. Returns the body index. For loaders and hand-built models (tests). With
  // `refresh` false the derived tables are left stale and the caller calls finalize()
  // after its last body (a loader: refreshing them per body is quadratic in the bodies).
  int add_body(int parent, JointType type, const Transform& placement,
               const Inertia& inertia, const std::string& name,
               const std::string& joint_name, bool refresh = true);

  // Names of the moving joints in velocity order, one per body >= 1.
  std::vector<std::string> joint_names() const;
  // The joints' names with their q and v slices, in velocity order (the name -> index map
  // for exchanging q, v or tau with a tool that numbers the joints otherwise).
  std::vector<JointIndex> joint_indices() const;
  // One joint's; throws std::out_of_range naming it and the model.
  JointIndex joint_index(const std::string& joint_name) const;
  bool has_joint(const std::string& joint_name) const;

  // Armature of every dof of the named joint (value >= 0, finite; the free flyer's six
  // dofs alike), or of all dofs at once (size nv). Throw std::out_of_range (unknown joint)
  // or std::invalid_argument (a negative or non-finite value, a wrong size) and leave the
  // armature unchanged. Configuration time; a Data needs no rebuild.
  void set_armature(const std::string& joint_name, double value);
  void set_armature(const Eigen::VectorXd& per_dof);
  // The joints that move no inertia at the neutral configuration: a prismatic joint or
  // free flyer whose subtree has no mass, a revolute joint whose subtree has no inertia
  // about its axis (massless links, point masses on the axis), and no armature. Each gives
  // M a zero column: fine for kinematics, singular for dynamics (a simulator refuses such
  // a model). An armature on the joint makes its column regular.
  std::vector<std::string> joints_moving_no_inertia() const;

  // Recomputes the derived index tables (subtree_end, parent_dof, support_dofs, masses)
  // from bodies; the builders call it once. Throws std::invalid_argument if the bodies
  // are not in depth-first order.
  void finalize();
};

}  // namespace sotvsa::dynamics
