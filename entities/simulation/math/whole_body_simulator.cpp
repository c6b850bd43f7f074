#include "simulation/math/whole_body_simulator.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "dynamics/math/center_of_mass.hpp"
#include "dynamics/math/centroidal.hpp"
#include "dynamics/math/cholesky.hpp"
#include "dynamics/math/configuration.hpp"
#include "dynamics/math/crba.hpp"
#include "dynamics/math/energy.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/rnea.hpp"

namespace sotvsa::simulation {

using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {
// Below this vertical load a foot's centre of pressure is not defined.
constexpr double kCopMinimumLoad = 1.0;  // [N]
}  // namespace

const char* to_string(SimulationStatus status) {
  switch (status) {
    case SimulationStatus::ok: return "ok";
    case SimulationStatus::diverged: return "diverged (non-finite or too fast state)";
    case SimulationStatus::singular_mass_matrix: return "singular mass matrix";
  }
  return "?";
}

void SimulatorSettings::validate() const {
  if (!(std::isfinite(dt) && dt > 0)) throw std::invalid_argument("simulator: dt must be > 0 [s]");
  if (substeps < 1 || substeps > 1000)
    throw std::invalid_argument("simulator: substeps must be in [1, 1000]");
  if (!(std::isfinite(joint_damping) && joint_damping >= 0))
    throw std::invalid_argument("simulator: joint_damping must be >= 0 [N m s/rad]");
  if (!(max_speed > 0)) throw std::invalid_argument("simulator: max_speed must be > 0");
  contact.validate();
}

std::vector<FootDescription> sole_corner_feet(const dynamics::Model& model,
                                              const std::vector<std::string>& sole_frames) {
  std::vector<FootDescription> feet;
  for (const std::string& sole : sole_frames) {
    FootDescription f{sole, {}};
    for (const char* corner : {"_front_left", "_front_right", "_back_left", "_back_right"})
      f.contact_frames.push_back(sole + corner);
    for (const std::string& name : f.contact_frames)
      if (!model.has_frame(name))
        throw std::invalid_argument("model '" + model.name + "' has no sole corner frame '" + name +
                                    "' (expected <sole>_front_left, _front_right, _back_left, _back_right)");
    feet.push_back(std::move(f));
  }
  return feet;
}

WholeBodySimulator::WholeBodySimulator(dynamics::Model model, std::vector<FootDescription> feet,
                                       SimulatorSettings settings)
    : model_(std::move(model)), data_(model_), monitor_(model_), settings_(std::move(settings)) {
  settings_.validate();
  if (!model_.has_free_flyer || model_.nbodies() < 2 ||
      model_.bodies[1].type != dynamics::JointType::free_flyer)
    throw std::invalid_argument("simulator: model '" + model_.name +
                                "' needs a free-flyer root (load it with RootJoint::free_flyer)");
  if (const std::vector<std::string> idle = model_.joints_moving_no_inertia(); !idle.empty()) {
    std::string names;
    for (const std::string& n : idle) names += (names.empty() ? "'" : ", '") + n + "'";
    throw std::invalid_argument("simulator: in model '" + model_.name + "' joint(s) " + names +
                                " move no inertia (the links they carry have no mass and no rotational "
                                "inertia, or only placeholders the loader dropped), so the mass matrix is "
                                "singular: give those links an <inertial>, or make the joints fixed");
  }
  for (int i = 1; i < model_.nbodies(); ++i) {
    const dynamics::Body& b = model_.bodies[i];
    if (b.type == dynamics::JointType::free_flyer) continue;
    for (int k = 0; k < b.nv; ++k) actuated_dofs_.push_back(b.idx_v + k);
  }
  auto frame_of = [&](const std::string& name) {
    if (!model_.has_frame(name))
      throw std::invalid_argument("simulator: model '" + model_.name + "' has no frame '" + name + "'");
    return model_.frame_id(name);
  };
  wrench_frame_ = settings_.wrench_frame.empty() ? frame_of(model_.bodies[1].name) : frame_of(settings_.wrench_frame);
  for (const FootDescription& f : feet) {
    Foot foot;
    foot.sole = frame_of(f.sole_frame);
    for (const std::string& c : f.contact_frames) {
      Point p;
      p.frame = frame_of(c);
      p.foot = static_cast<int>(feet_.size());
      p.body = model_.frames[p.frame].body;
      p.J.setZero(3, static_cast<Eigen::Index>(model_.support_dofs[p.body].size()));
      points_.push_back(std::move(p));
    }
    feet_.push_back(foot);
  }
  const int nv = model_.nv;
  q_.resize(model_.nq);
  v_.setZero(nv);
  free_rhs_.setZero(nv);
  rhs_.setZero(nv);
  dv_.setZero(nv);
  v_next_.setZero(nv);
  dq_.setZero(nv);
  zero_.setZero(nv);
  M0_.setZero(nv, nv);
  dynamics::neutral(model_, q_);
  set_state(q_, v_);
}

void WholeBodySimulator::set_contact_parameters(const GroundContactParameters& contact) {
  contact.validate();
  settings_.contact = contact;
}

void WholeBodySimulator::set_timing(double dt, int substeps) {
  SimulatorSettings s = settings_;
  s.dt = dt;
  s.substeps = substeps;
  s.validate();
  settings_ = s;
}

void WholeBodySimulator::set_joint_damping(double damping) {
  SimulatorSettings s = settings_;
  s.joint_damping = damping;
  s.validate();
  settings_ = s;
}

void WholeBodySimulator::set_state(const ConstVec& q, const ConstVec& v) {
  if (q.size() != model_.nq || v.size() != model_.nv)
    throw std::invalid_argument("simulator: set_state needs q of size " + std::to_string(model_.nq) +
                                " and v of size " + std::to_string(model_.nv) + ", got " +
                                std::to_string(q.size()) + " and " + std::to_string(v.size()));
  if (!q.allFinite() || !v.allFinite()) throw std::invalid_argument("simulator: set_state with a non-finite value");
  q_ = q;
  dynamics::normalize(model_, q_);
  v_ = v;
  for (Point& p : points_) {
    p.anchor = ContactAnchor{};
    p.law = ContactResponse{};
    p.mode = ContactMode::separated;
    p.force.setZero();
    p.force_sum.setZero();
  }
  time_ = 0.0;
  steps_ = 0;
  passes_ = 0;
  status_ = SimulationStatus::ok;
  dynamics::forward_kinematics(model_, data_, q_);
  contact_geometry();
  foot_results();
}

void WholeBodySimulator::joint_positions(Eigen::Ref<Eigen::VectorXd> out) const {
  // Every actuated dof is a 1-dof joint whose q index is its body's idx_q.
  for (int a = 0; a < na(); ++a) out[a] = q_[model_.bodies[model_.dof_body[actuated_dofs_[a]]].idx_q];
}

void WholeBodySimulator::joint_velocities(Eigen::Ref<Eigen::VectorXd> out) const {
  for (int a = 0; a < na(); ++a) out[a] = v_[actuated_dofs_[a]];
}

void WholeBodySimulator::contact_geometry() {
  for (Point& p : points_) p.position = dynamics::update_frame_placement(model_, data_, p.frame).p;
  for (Foot& f : feet_) f.origin = dynamics::update_frame_placement(model_, data_, f.sole).p;
}

void WholeBodySimulator::step(const ConstVec& tau, const Vector6d& external_wrench) {
  if (status_ != SimulationStatus::ok) return;
  const int n = settings_.substeps;
  const double h = settings_.dt / n;
  for (Point& p : points_) p.force_sum.setZero();
  for (int s = 0; s < n && status_ == SimulationStatus::ok; ++s) {
    substep(tau, external_wrench, h);
    for (Point& p : points_) p.force_sum += p.force;
  }
  if (status_ != SimulationStatus::ok) return;
  // The step's forces are the substeps' mean: the impulse they gave over dt.
  for (Point& p : points_) p.force = p.force_sum / n;
  foot_results();
  ++steps_;
}

void WholeBodySimulator::point_kinematics(Point& pt) {
  const Vector3d p = dynamics::update_frame_placement(model_, data_, pt.frame).p;
  pt.position = p;
  pt.velocity.setZero();
  const std::vector<int>& support = model_.support_dofs[pt.body];
  for (std::size_t a = 0; a < support.size(); ++a) {
    const int k = support[a];
    const Vector3d lin = data_.J.col(k).head<3>();
    const Vector3d ang = data_.J.col(k).tail<3>();
    // World-spatial column (velocity of the point at the world origin, angular velocity):
    // the point's velocity is v_O + w x p.
    pt.J.col(static_cast<Eigen::Index>(a)) = lin + ang.cross(p);
    pt.velocity += pt.J.col(static_cast<Eigen::Index>(a)) * v_[k];
  }
}

void WholeBodySimulator::substep(const ConstVec& tau, const Vector6d& wrench, double h) {
  dynamics::crba(model_, data_, q_);                 // M, oMi, J (world)
  dynamics::nonlinear_effects(model_, data_, q_, v_);  // b(q, v)
  const double B = settings_.joint_damping;
  free_rhs_ = -data_.nle;
  M0_ = data_.M;
  for (int a = 0; a < na(); ++a) {
    const int k = actuated_dofs_[a];
    free_rhs_[k] += tau[a] - B * v_[k];
    M0_(k, k) += h * B;  // the viscous friction at the end of the step
  }
  if (!wrench.isZero(0.0)) {
    const Vector3d p = dynamics::update_frame_placement(model_, data_, wrench_frame_).p;
    const Vector3d f = wrench.head<3>();
    const Vector3d n_origin = wrench.tail<3>() + p.cross(f);  // the moment about the world origin
    for (const int k : model_.support_dofs[model_.frames[wrench_frame_].body])
      free_rhs_[k] += data_.J.col(k).head<3>().dot(f) + data_.J.col(k).tail<3>().dot(n_origin);
  }
  free_rhs_ *= h;
  for (Foot& f : feet_) f.origin = dynamics::update_frame_placement(model_, data_, f.sole).p;
  for (Point& p : points_) {
    point_kinematics(p);
    p.law = evaluate_ground_contact(settings_.contact, p.position, p.velocity, p.anchor);
    p.mode = p.law.mode;
  }
  // The modes only go stick -> slip -> released within a step, so this ends, with the
  // last solve consistent with its modes.
  const int max_passes = 2 * npoints() + 1;
  for (passes_ = 1;; ++passes_) {
    if (!solve_pass(h)) {
      status_ = SimulationStatus::singular_mass_matrix;
      return;
    }
    if (!settle_modes() || passes_ >= max_passes) break;
  }
  if (!v_next_.allFinite() || v_next_.lpNorm<Eigen::Infinity>() > settings_.max_speed) {
    status_ = SimulationStatus::diverged;  // keep the last good state
    return;
  }
  v_ = v_next_;
  dq_ = h * v_;
  dynamics::integrate(model_, q_, dq_, q_);
  for (Point& p : points_)
    if (p.mode == ContactMode::slip)
      drag_anchor(settings_.contact, (p.position + h * p.velocity_next).head<2>(), p.force.z(), p.anchor);
  time_ += h;
}

bool WholeBodySimulator::solve_pass(double h) {
  data_.M = M0_;
  rhs_ = free_rhs_;
  for (Point& pt : points_) {
    if (pt.mode == ContactMode::separated) continue;
    const ContactResponse& law = pt.law;
    // f(end of step) ~ f0 - K (p+ - p) - C (p'+ - p'),  p+ - p = h p'+ = h J (v + dv)
    const Vector3d w = h * h * law.stiffness + h * law.damping;
    const Vector3d g = h * (law.force - h * law.stiffness.cwiseProduct(pt.velocity));
    const std::vector<int>& support = model_.support_dofs[pt.body];
    const auto ns = static_cast<Eigen::Index>(support.size());
    for (Eigen::Index a = 0; a < ns; ++a) {
      const int ka = support[static_cast<std::size_t>(a)];
      rhs_[ka] += pt.J.col(a).dot(g);
      const Vector3d wJa = w.cwiseProduct(pt.J.col(a));
      // support is ascending and a chain: (ka, kb) with kb <= ka is in M's lower pattern,
      // the only part the factorisation reads.
      for (Eigen::Index b = 0; b <= a; ++b) data_.M(ka, support[static_cast<std::size_t>(b)]) += wJa.dot(pt.J.col(b));
    }
  }
  if (!dynamics::factorize_mass_matrix(model_, data_)) return false;
  dv_ = rhs_;
  dynamics::solve_mass_matrix(model_, data_, dv_);
  v_next_ = v_ + dv_;
  for (Point& pt : points_) {
    if (pt.mode == ContactMode::separated) {
      pt.force.setZero();
      continue;
    }
    const std::vector<int>& support = model_.support_dofs[pt.body];
    pt.velocity_next.setZero();
    for (std::size_t a = 0; a < support.size(); ++a)
      pt.velocity_next += pt.J.col(static_cast<Eigen::Index>(a)) * v_next_[support[a]];
    pt.force = pt.law.force - h * pt.law.stiffness.cwiseProduct(pt.velocity_next) -
               pt.law.damping.cwiseProduct(pt.velocity_next - pt.velocity);
  }
  return true;
}

bool WholeBodySimulator::settle_modes() {
  bool changed = false;
  const GroundContactParameters& c = settings_.contact;
  for (Point& pt : points_) {
    if (pt.mode == ContactMode::separated) continue;
    const double fn = pt.force.z();
    if (fn < 0.0) {  // the linearised law would pull the point down: it leaves the ground
      pt.mode = ContactMode::separated;
      pt.law = ContactResponse{};
      pt.anchor.set = false;  // it lets go: a later touchdown grips afresh
      changed = true;
      continue;
    }
    if (pt.mode == ContactMode::stick) {
      const Vector2d ft = pt.force.head<2>();
      const double norm = ft.norm();
      if (norm > c.friction * fn * (1.0 + 1e-12) && norm > 0.0) {
        set_slip(c, fn, ft / norm, pt.law);
        pt.mode = ContactMode::slip;
        changed = true;
      }
    }
  }
  return changed;
}

void WholeBodySimulator::foot_results() {
  for (Foot& f : feet_) {
    f.wrench.setZero();
    f.in_contact = false;
  }
  for (int i = 0; i < nfeet(); ++i) {
    Foot& f = feet_[i];
    double fz = 0.0;
    Vector3d moment_z = Vector3d::Zero();  // sum f_z,i p_i
    for (const Point& p : points_) {
      if (p.foot != i) continue;
      f.wrench.head<3>() += p.force;
      f.wrench.tail<3>() += (p.position - f.origin).cross(p.force);
      if (p.mode != ContactMode::separated) f.in_contact = true;
      fz += p.force.z();
      moment_z += p.force.z() * p.position;
    }
    if (fz > kCopMinimumLoad) {
      f.cop = moment_z / fz;
    } else {
      f.cop = f.origin;
    }
    f.cop.z() = settings_.contact.ground_height;
  }
}

const SimulationMonitors& WholeBodySimulator::monitors() {
  SimulationMonitors& m = monitors_;
  dynamics::center_of_mass(model_, monitor_, q_, v_, zero_);
  m.com = monitor_.com;
  m.com_velocity = monitor_.vcom;
  dynamics::centroidal_momentum_matrix(model_, monitor_, q_, v_);  // also oMi at q
  m.linear_momentum = monitor_.hg.lin;
  m.angular_momentum = monitor_.hg.ang;
  m.kinetic_energy = dynamics::kinetic_energy(model_, monitor_, q_, v_);
  m.potential_energy = dynamics::potential_energy(model_, monitor_, q_);
  const GroundContactParameters& c = settings_.contact;
  m.contact_energy = 0.0;
  for (const Point& p : points_) {
    if (p.mode == ContactMode::separated) continue;  // a point that does not push stores nothing
    const Vector3d x = dynamics::update_frame_placement(model_, monitor_, p.frame).p;
    const double delta = c.ground_height - x.z();
    if (delta <= 0) continue;
    m.contact_energy += 0.5 * c.stiffness * delta * delta;
    if (p.anchor.set) m.contact_energy += 0.5 * c.tangential_stiffness * (x.head<2>() - p.anchor.position).squaredNorm();
  }
  return m;
}

}  // namespace sotvsa::simulation
