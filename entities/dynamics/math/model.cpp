#include "dynamics/math/model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace sotvsa::dynamics {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

template <class V>
void append(V& vec, int n, double value) {
  const auto old = vec.size();
  vec.conservativeResize(old + n);
  vec.tail(n).setConstant(value);
}
}  // namespace

Model::Model() {
  Body world;
  world.name = kWorldName;
  world.joint_name = kWorldName;
  world.type = JointType::root;
  bodies.push_back(world);
  frames.push_back(Frame{kWorldName, 0, Transform::identity()});
  finalize();
}

int Model::frame_id(const std::string& frame_name) const {
  for (int i = 0; i < nframes(); ++i)
    if (frames[i].name == frame_name) return i;
  throw std::out_of_range("model '" + name + "' has no frame named '" + frame_name + "'");
}

bool Model::has_frame(const std::string& frame_name) const {
  for (const auto& f : frames)
    if (f.name == frame_name) return true;
  return false;
}

int Model::body_id(const std::string& body_name) const {
  for (int i = 0; i < nbodies(); ++i)
    if (bodies[i].name == body_name) return i;
  throw std::out_of_range("model '" + name + "' has no body named '" + body_name + "'");
}

int Model::add_frame(const std::string& frame_name, const std::string& parent_frame,
                     const Transform& placement) {
  if (has_frame(frame_name))
    throw std::invalid_argument("model '" + name + "' already has a frame named '" +
                                frame_name + "'");
  const Frame& parent = frames[frame_id(parent_frame)];
  frames.push_back(Frame{frame_name, parent.body, parent.placement * placement});
  return nframes() - 1;
}

int Model::add_body(int parent, JointType type, const Transform& placement,
                    const Inertia& inertia, const std::string& body_name,
                    const std::string& joint_name, bool refresh) {
  if (parent < 0 || parent >= nbodies())
    throw std::invalid_argument("add_body '" + body_name + "': no parent body " +
                                std::to_string(parent));
  if (type == JointType::root)
    throw std::invalid_argument("add_body '" + body_name + "': a body needs a joint");
  if (type == JointType::free_flyer && (parent != 0 || nbodies() != 1))
    throw std::invalid_argument("add_body '" + body_name +
                                "': a free flyer must be the first body, on the world");
  Body b;
  b.name = body_name;
  b.joint_name = joint_name;
  b.type = type;
  b.parent = parent;
  b.placement = placement;
  b.inertia = inertia;
  b.idx_q = nq;
  b.idx_v = nv;
  b.nq = type == JointType::free_flyer ? 7 : 1;
  b.nv = type == JointType::free_flyer ? 6 : 1;
  if (type == JointType::free_flyer) has_free_flyer = true;
  nq += b.nq;
  nv += b.nv;
  if (type == JointType::free_flyer) {
    append(lower_position, 7, -kInf);
    append(upper_position, 7, kInf);
    // The quaternion is within [-1, 1] whatever the limits say; clamp leaves it alone.
  } else {
    append(lower_position, 1, -kInf);
    append(upper_position, 1, kInf);
  }
  append(velocity_limit, b.nv, kInf);
  append(effort_limit, b.nv, kInf);
  append(armature, b.nv, 0.0);
  bodies.push_back(b);
  frames.push_back(Frame{body_name, nbodies() - 1, Transform::identity()});
  if (refresh) finalize();
  return nbodies() - 1;
}

std::vector<std::string> Model::joint_names() const {
  std::vector<std::string> names;
  for (int i = 1; i < nbodies(); ++i) names.push_back(bodies[i].joint_name);
  return names;
}

std::vector<JointIndex> Model::joint_indices() const {
  std::vector<JointIndex> out;
  out.reserve(static_cast<std::size_t>(nbodies() - 1));
  for (int i = 1; i < nbodies(); ++i) {
    const Body& b = bodies[i];
    out.push_back(JointIndex{b.joint_name, i, b.idx_q, b.nq, b.idx_v, b.nv});
  }
  return out;
}

bool Model::has_joint(const std::string& joint_name) const {
  for (int i = 1; i < nbodies(); ++i)
    if (bodies[i].joint_name == joint_name) return true;
  return false;
}

JointIndex Model::joint_index(const std::string& joint_name) const {
  for (int i = 1; i < nbodies(); ++i) {
    const Body& b = bodies[i];
    if (b.joint_name == joint_name) return JointIndex{b.joint_name, i, b.idx_q, b.nq, b.idx_v, b.nv};
  }
  throw std::out_of_range("model '" + name + "' has no joint named '" + joint_name + "'");
}

namespace {
void check_armature(const Model& m, const std::string& where, double value) {
  if (!std::isfinite(value) || value < 0.0)
    throw std::invalid_argument("model '" + m.name + "': armature of " + where + " must be finite and >= 0, not " +
                                std::to_string(value));
}
}  // namespace

void Model::set_armature(const std::string& joint_name, double value) {
  const JointIndex j = joint_index(joint_name);
  check_armature(*this, "joint '" + joint_name + "'", value);
  armature.segment(j.idx_v, j.nv).setConstant(value);
}

void Model::set_armature(const Eigen::VectorXd& per_dof) {
  if (per_dof.size() != nv)
    throw std::invalid_argument("model '" + name + "': armature needs " + std::to_string(nv) + " values (one per dof), not " +
                                std::to_string(per_dof.size()));
  for (int k = 0; k < nv; ++k) check_armature(*this, "dof " + std::to_string(k), per_dof[k]);
  armature = per_dof;
}

std::vector<std::string> Model::joints_moving_no_inertia() const {
  // Composite inertias at the neutral configuration (every joint at 0), each in its
  // body's frame: a backward sweep adds each body's into its parent's through the joint
  // placement. A joint moves its composite along S: a prismatic joint (along z) moves its
  // mass, a revolute joint (about z through the frame origin) its inertia about that axis
  // (I is about the frame origin), a free flyer its mass. Zero: M has a zero column. A
  // mass may lie on a revolute axis only at this configuration and off it elsewhere
  // (downstream joints moving it): the check is at the neutral configuration, where a
  // simulation of the model would start from, not a proof for every configuration.
  const int nb = nbodies();
  std::vector<Inertia> composite(static_cast<std::size_t>(nb));
  for (int i = 0; i < nb; ++i) composite[i] = bodies[i].inertia;
  for (int i = nb - 1; i >= 1; --i) {
    const int p = bodies[i].parent;
    if (p > 0) composite[p] += composite[i].transformed(bodies[i].placement);
  }
  std::vector<std::string> names;
  for (int i = 1; i < nb; ++i) {
    const Inertia& c = composite[i];
    // Relative to the subtree's own scale (mass times a metre squared, and its tensor).
    // The armature counts on every dof of the joint (the free flyer's smallest of six).
    const double rotor = armature.segment(bodies[i].idx_v, bodies[i].nv).minCoeff();
    const double scale = c.m + c.I.cwiseAbs().maxCoeff() + rotor;
    const double moved = (bodies[i].type == JointType::revolute ? c.I(2, 2) : c.m) + rotor;
    if (!(moved > 1e-12 * scale)) names.push_back(bodies[i].joint_name);
  }
  return names;
}

void Model::finalize() {
  const int nb = nbodies();
  subtree_end.assign(nb, 0);
  for (int i = nb - 1; i >= 0; --i) {
    if (i > 0 && bodies[i].parent >= i)
      throw std::invalid_argument("model '" + name + "': body '" + bodies[i].name +
                                  "' comes before its parent (bodies must be in "
                                  "depth-first order)");
    subtree_end[i] = std::max(subtree_end[i], i + 1);
    if (i > 0) {
      auto& pe = subtree_end[bodies[i].parent];
      pe = std::max(pe, subtree_end[i]);
    }
  }
  // Depth-first (pre)order: every body between a parent and its child descends from
  // that parent, so subtrees are contiguous ranges. By induction over i it is enough that
  // the body just before i is the parent or descends from it (O(depth) per body).
  for (int i = 1; i < nb; ++i) {
    const int p = bodies[i].parent;
    int a = i - 1;
    while (a > p) a = bodies[a].parent;
    if (a != p)
      throw std::invalid_argument("model '" + name + "': body '" + bodies[i].name +
                                  "' breaks the depth-first order of the bodies");
  }
  parent_dof.assign(nv, -1);
  dof_body.assign(nv, 0);
  support_dofs.assign(nb, {});
  total_mass = 0.0;
  for (int i = 1; i < nb; ++i) {
    const Body& b = bodies[i];
    const Body& parent = bodies[b.parent];
    const int last_parent_dof = b.parent == 0 ? -1 : parent.idx_v + parent.nv - 1;
    for (int k = 0; k < b.nv; ++k) {
      parent_dof[b.idx_v + k] = k == 0 ? last_parent_dof : b.idx_v + k - 1;
      dof_body[b.idx_v + k] = i;
    }
    support_dofs[i] = support_dofs[b.parent];
    for (int k = 0; k < b.nv; ++k) support_dofs[i].push_back(b.idx_v + k);
    total_mass += b.inertia.m;
  }
  dof_ancestors.clear();
  dof_ancestors_begin.assign(nv + 1, 0);
  for (int k = 0; k < nv; ++k) {
    dof_ancestors_begin[k] = static_cast<int>(dof_ancestors.size());
    const auto first = dof_ancestors.size();
    for (int i = parent_dof[k]; i >= 0; i = parent_dof[i]) dof_ancestors.push_back(i);
    std::reverse(dof_ancestors.begin() + static_cast<long>(first), dof_ancestors.end());
  }
  dof_ancestors_begin[nv] = static_cast<int>(dof_ancestors.size());
}

}  // namespace sotvsa::dynamics
