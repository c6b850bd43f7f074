// A whole-body simulator: a free-floating robot under joint torques, standing on (or
// falling onto) a flat ground through compliant point contacts at its sole corners.
//
// One idea: a linearly implicit (semi-implicit) Euler step, implicit only in what is
// stiff. The contact springs and dampers (ground_contact.hpp) and the joints' viscous
// friction are linearised at the start of the step and taken at the end of it, so that
//   (M + h^2 sum J'KJ + h sum J'CJ + h B) dv = h (tau - b(q, v) - B v + sum J'(f0 - h K J v))
//   v+ = v + dv,   q+ = q (+) h v+               (the exponential map of configuration.hpp)
// and the force each point applies during the step is f = f0 - h K J v+ - C J dv. A
// stiff spring-damper treated this way is stable for any stiffness and damping at any h
// (the linear test equation gives |v+/v| < 1), while gravity, Coriolis and the joint
// torques stay explicit as in symplectic Euler. Each contact point moves with the dofs
// that support its body, a chain from the root, so J'KJ only touches entries of M that
// are already nonzero: the sum keeps M's tree sparsity and the library's sparse LTDL
// factorisation (cholesky.hpp) solves it without fill-in.
// The contact modes are an active set settled within the step: a point whose implicit
// normal force would be negative (the ground pulling) is released, a sticking point whose
// implicit tangential force leaves the friction cone slips, and the step is solved again
// (at most a few passes; usually one).
//
// Model / workspace style: everything is allocated in the constructor; step() allocates
// nothing and throws nothing. A non-finite or diverging state (|v| above a bound, or a
// mass matrix that cannot be factorised) is not integrated: the state stays at the last
// good step and status() says why, until set_state().
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "dynamics/math/data.hpp"
#include "dynamics/math/model.hpp"
#include "simulation/math/ground_contact.hpp"

namespace sotvsa::simulation {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using ConstVec = Eigen::Ref<const Eigen::VectorXd>;

// A foot: its sole frame (wrenches and the centre of pressure are reported about it) and
// the frames of its contact points (the sole corners).
struct FootDescription {
  std::string sole_frame;
  std::vector<std::string> contact_frames;
};

// The feet of a model whose soles follow the hrp2_vsa convention: for each sole frame S,
// the corner frames S_front_left, S_front_right, S_back_left, S_back_right. Throws
// std::invalid_argument naming a missing frame.
std::vector<FootDescription> sole_corner_feet(const dynamics::Model& model,
                                              const std::vector<std::string>& sole_frames);

struct SimulatorSettings {
  double dt = 1e-4;     // one step [s] (10 kHz)
  int substeps = 1;     // a step is this many substeps of dt / substeps with the same tau
  GroundContactParameters contact;
  double joint_damping = 0.0;  // viscous friction of every actuated joint [N m s/rad]
  double max_speed = 1e3;      // |v|_inf above this is a divergence [m/s, rad/s]
  std::string wrench_frame;    // where the external wrench acts ("": the root body's frame)

  void validate() const;  // throws std::invalid_argument
};

enum class SimulationStatus { ok, diverged, singular_mass_matrix };
const char* to_string(SimulationStatus status);

// Quantities for monitoring, computed on request (monitors()) from the current state.
struct SimulationMonitors {
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d linear_momentum = Eigen::Vector3d::Zero();   // world axes
  Eigen::Vector3d angular_momentum = Eigen::Vector3d::Zero();  // about the CoM, world axes
  double kinetic_energy = 0.0;
  double potential_energy = 0.0;  // - sum m_i g . c_i
  // Elastic energy in the normal (k delta^2 / 2) and anchor springs of the points that
  // pushed in the last step, at the current state.
  double contact_energy = 0.0;
  double total_energy() const { return kinetic_energy + potential_energy; }
};

class WholeBodySimulator {
public:
  // Configuration (allocates, may throw std::invalid_argument): the model must have a
  // free flyer; `feet` may be empty (no contact at all).
  WholeBodySimulator(dynamics::Model model, std::vector<FootDescription> feet,
                     SimulatorSettings settings = {});

  const dynamics::Model& model() const { return model_; }
  const SimulatorSettings& settings() const { return settings_; }
  int nq() const { return model_.nq; }
  int nv() const { return model_.nv; }
  int na() const { return static_cast<int>(actuated_dofs_.size()); }  // joint torques
  int npoints() const { return static_cast<int>(points_.size()); }
  int nfeet() const { return static_cast<int>(feet_.size()); }

  // Setting changes (configuration time; they keep the state). Throw std::invalid_argument.
  void set_contact_parameters(const GroundContactParameters& contact);
  void set_timing(double dt, int substeps);
  void set_joint_damping(double damping);

  // The state: q (nq, quaternion normalised here) and v (nv). Clears the anchors, the
  // forces and the status; the anchors are set again at the next touchdown.
  void set_state(const ConstVec& q, const ConstVec& v);
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& v() const { return v_; }
  double time() const { return time_; }
  long steps() const { return steps_; }

  // One step of dt under joint torques tau (na, in the model's joint order) and an
  // external wrench (f, n) in world axes, n about the wrench frame's origin. No allocation,
  // no exception; does nothing once the status is not ok.
  void step(const ConstVec& tau, const Vector6d& external_wrench = Vector6d::Zero());
  SimulationStatus status() const { return status_; }

  // Joint positions and velocities of the actuated joints (na each), for per-joint
  // actuator simulators.
  void joint_positions(Eigen::Ref<Eigen::VectorXd> out) const;
  void joint_velocities(Eigen::Ref<Eigen::VectorXd> out) const;
  const std::vector<int>& actuated_dofs() const { return actuated_dofs_; }

  // Contact results of the last step (the forces the step applied, the positions at its
  // start). Points are numbered foot by foot in the order of the descriptions.
  const Eigen::Vector3d& point_force(int i) const { return points_[i].force; }
  const Eigen::Vector3d& point_position(int i) const { return points_[i].position; }
  ContactMode point_mode(int i) const { return points_[i].mode; }
  int point_foot(int i) const { return points_[i].foot; }
  const std::string& point_frame(int i) const { return model_.frames[points_[i].frame].name; }
  // Wrench (f, n) of the ground on the foot, world axes, moment about the sole frame origin.
  const Vector6d& foot_wrench(int f) const { return feet_[f].wrench; }
  // Centre of pressure on the ground (z = ground height); the sole origin's projection
  // when the foot carries less than 1 N.
  const Eigen::Vector3d& foot_cop(int f) const { return feet_[f].cop; }
  bool foot_in_contact(int f) const { return feet_[f].in_contact; }
  const std::string& foot_sole_frame(int f) const { return model_.frames[feet_[f].sole].name; }
  int active_set_passes() const { return passes_; }  // of the last step (1 when nothing changed)

  // CoM, momentum, energies of the current state (own workspace; no allocation).
  const SimulationMonitors& monitors();
  // What the last monitors() call computed (for callers that cache per step).
  const SimulationMonitors& monitors_cached() const { return monitors_; }

private:
  struct Point {
    int frame = 0, foot = 0;
    int body = 0;  // model.support_dofs[body]: the dofs that move the point (a chain)
    Eigen::Matrix<double, 3, Eigen::Dynamic> J;  // point Jacobian on `support`, world axes
    Eigen::Vector3d position = Eigen::Vector3d::Zero(), velocity = Eigen::Vector3d::Zero();
    Eigen::Vector3d velocity_next = Eigen::Vector3d::Zero();
    ContactAnchor anchor;
    ContactResponse law;
    ContactMode mode = ContactMode::separated;
    Eigen::Vector3d force = Eigen::Vector3d::Zero();      // of the last substep
    Eigen::Vector3d force_sum = Eigen::Vector3d::Zero();  // over the step's substeps
  };
  struct Foot {
    int sole = 0;
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // sole origin at the step's start
    Vector6d wrench = Vector6d::Zero();
    Eigen::Vector3d cop = Eigen::Vector3d::Zero();
    bool in_contact = false;
  };

  void substep(const ConstVec& tau, const Vector6d& wrench, double h);
  void point_kinematics(Point& pt);
  bool solve_pass(double h);  // one linear solve with the current modes; false: singular
  bool settle_modes();        // the active-set check; true if a mode changed
  void foot_results();
  void contact_geometry();    // point positions and sole origins at q (no forces)

  dynamics::Model model_;
  dynamics::Data data_;     // the step's workspace
  dynamics::Data monitor_;  // monitors(), so that reading them never disturbs a step
  SimulatorSettings settings_;
  std::vector<int> actuated_dofs_;
  int wrench_frame_ = 0;
  std::vector<Point> points_;
  std::vector<Foot> feet_;

  Eigen::VectorXd q_, v_;
  Eigen::VectorXd free_rhs_;   // h (tau - b - B v) + h J_ext' w
  Eigen::VectorXd rhs_, dv_, v_next_, dq_, zero_;
  Eigen::MatrixXd M0_;         // M + h B, the matrix before the contact terms
  double time_ = 0.0;
  long steps_ = 0;
  int passes_ = 0;
  SimulationStatus status_ = SimulationStatus::ok;
  SimulationMonitors monitors_;
};

}  // namespace sotvsa::simulation
