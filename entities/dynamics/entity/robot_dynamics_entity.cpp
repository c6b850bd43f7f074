// RobotDynamics: a robot model (URDF) and its rigid-body algorithms as signals.
//
// Inputs q, v, dv (configuration, velocity, acceleration; v and dv default to 0, q to
// the neutral configuration). Outputs M, b, g, tau = RNEA(q, v, dv), the centre of mass,
// its Jacobian and drift, the centroidal momentum matrix, momentum and drift, and the
// energies; each declares only the inputs it reads, so a change of v does not recompute
// M. `add_frame(name)` adds the signals <name>_placement (4x4), <name>_J (6 x nv, world
// axes at the frame origin) and <name>_dJv (6) for one frame; all frame signals share one
// kinematics pass (forward kinematics + joint Jacobians) per new q.
//
// Two Data workspaces: one for the frame kinematics pass, one for the algorithms that run
// their own passes, so the lazy order in which signals are read never mixes them.
//
// Loading (urdf.hpp): inertias that violate the triangle inequality load with one warning
// (printed, and kept for `warnings()`); `strict_inertia = true` refuses them. Bodies are
// numbered depth first, sibling subtrees in file order: `joints()` lists the joints in v
// order, `idx_q(name)` and `idx_v(name)` give their 0-based slices. `armature` (nv values,
// v order; or `set_armature(joint, value)`) is the rotor inertia each dof adds to M, tau
// and the kinetic energy (model.hpp; b and g do not change); a reload takes the file's
// (Drake's transmission extension, else zero) and then keeps the value of every joint of
// the same name that was set here.
#include "dynamics_entities.hpp"

#include "dynamics/math/center_of_mass.hpp"
#include "dynamics/math/centroidal.hpp"
#include "dynamics/math/configuration.hpp"
#include "dynamics/math/crba.hpp"
#include "dynamics/math/data.hpp"
#include "dynamics/math/energy.hpp"
#include "dynamics/math/jacobian.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/model.hpp"
#include "dynamics/math/rnea.hpp"
#include "dynamics/math/urdf.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <cstdio>
#include <memory>

namespace sotvsa::dynamics {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

class RobotDynamics final : public Entity {
public:
  RobotDynamics(Graph& g, std::string name)
      : Entity(g, std::move(name), "RobotDynamics",
               "a URDF robot model and its rigid-body dynamics (M, b, g, RNEA, CoM, centroidal momentum)") {
    add_parameter("free_flyer", free_flyer_, "floating base: q = (x, y, z, qx, qy, qz, qw, joints), v = (v, w, joints)",
                  {}, [this] {
                    if (!urdf_.empty()) load(urdf_);  // the same robot with the other root
                  });
    add_parameter("strict_inertia", strict_inertia_,
                  "refuse URDF inertias that violate the triangle inequality (default: load them with a warning)", {},
                  [this] {
                    if (!urdf_.empty()) load(urdf_);  // the same file under the other policy
                  });
    add_parameter("urdf", urdf_, "URDF file to load (setting it loads the model; a bad file keeps the old one)",
                  [this](const std::string& path) { load(path); });
    add_parameter(
        "armature", armature_,
        "rotor inertia of each dof (nv values, v order; >= 0), added to M's diagonal, RNEA and the kinetic energy",
        [this](const VectorXd& value) {
          Model& m = model_for_edit();
          try {
            m.set_armature(value);  // checked: a refused value leaves the model's as it was
          } catch (const std::exception& e) {
            throw Error(e.what(), this->name() + ".armature",
                        "give " + std::to_string(m.nv) + " values >= 0, in v order (see " + this->name() + ":joints())");
          }
        });
    add_typed_command("set_armature", "set the rotor inertia of one joint's dofs (>= 0)",
                      {{"joint", "a joint name (see joints())"}, {"value", "kg m^2 (kg if prismatic)"}},
                      [this](const std::string& joint, double value) {
                        try {
                          model_for_edit().set_armature(joint, value);
                        } catch (const std::exception& e) {
                          throw Error(e.what(), this->name() + ":set_armature",
                                      "see " + this->name() + ":joints() for the names");
                        }
                        armature_ = model_->armature;
                        touch_parameters();
                      });
    add_typed_command("joints", "names of the moving joints in v order (the free flyer is root_joint)", [this] {
      std::string all;
      for (const auto& j : model().joint_indices()) all += (all.empty() ? "" : " ") + j.name;
      return all;
    });
    add_typed_command("idx_q", "index (0-based) of a joint's first coordinate in q", {{"joint", "a joint name"}},
                      [this](const std::string& j) { return static_cast<std::int64_t>(joint(j, "idx_q").idx_q); });
    add_typed_command("idx_v", "index (0-based) of a joint's first velocity in v (and in tau, M's rows)",
                      {{"joint", "a joint name"}},
                      [this](const std::string& j) { return static_cast<std::int64_t>(joint(j, "idx_v").idx_v); });
    add_typed_command("warnings", "the warnings of the last model load, one per line (\"\" if none)", [this] {
      std::string all;
      for (const auto& w : model().load_warnings) all += (all.empty() ? "" : "\n") + w;
      return all;
    });
    add_typed_command("add_frame", "add <frame>_placement, <frame>_J and <frame>_dJv signals for a frame of the model",
                      {{"frame", "a URDF link or frame name"}},
                      [this](const std::string& frame) { add_frame_signals(frame); });
    add_typed_command("frames", "names of the model's frames", [this] {
      std::string all;
      for (const auto& f : model().frames) all += (all.empty() ? "" : " ") + f.name;
      return all;
    });
    add_typed_command("nq", "size of q", [this] { return static_cast<std::int64_t>(model().nq); });
    add_typed_command("nv", "size of v", [this] { return static_cast<std::int64_t>(model().nv); });
    add_typed_command("lower_position_limit", "the joints' lower position limits as the file gives them (nq, q order; "
                                              "-inf where none, the free flyer's too)",
                      [this] { return Eigen::VectorXd(model().lower_position); });
    add_typed_command("upper_position_limit", "the joints' upper position limits (nq, q order; +inf where none)",
                      [this] { return Eigen::VectorXd(model().upper_position); });
    add_typed_command("mass", "total mass [kg]", [this] {
      double m = 0;
      for (const auto& b : model().bodies) m += b.inertia.m;
      return m;
    });
    M_.depends_on({&q_});
    g_.depends_on({&q_});
    b_.depends_on({&q_, &v_});
    com_.depends_on({&q_});
    Jcom_.depends_on({&q_});
    com_drift_.depends_on({&q_, &v_});
    Ag_.depends_on({&q_});
    hg_.depends_on({&q_, &v_});
    dAg_v_.depends_on({&q_, &v_});
    kinematics_.depends_on({&q_});
    T_.depends_on({&q_, &v_});
    V_.depends_on({&q_});
  }

private:
  const Model& model() const {
    if (!model_) throw Error("no robot model loaded", name(), "set " + name() + ".urdf = \"path/to/robot.urdf\" first");
    return *model_;
  }
  Model& model_for_edit() {
    model();
    return *model_;
  }
  Data& dyn() {
    model();
    return *data_;
  }
  JointIndex joint(const std::string& joint_name, const char* command) const {
    try {
      return model().joint_index(joint_name);
    } catch (const std::out_of_range& e) {
      throw Error(e.what(), name() + ":" + command, "see " + name() + ":joints() for the names");
    }
  }

  void load(const std::string& path) {
    Model m = [&] {
      UrdfOptions options;
      options.root = free_flyer_ ? RootJoint::free_flyer : RootJoint::fixed;
      options.strict_inertia = strict_inertia_;
      options.warn = [this](const std::string& w) { std::fprintf(stderr, "warning: %s.urdf: %s\n", name().c_str(), w.c_str()); };
      try {
        return load_urdf(path, options);
      } catch (const std::exception& e) {
        throw Error(e.what(), name() + ".urdf", "check the file; the previous model (if any) is kept");
      }
    }();
    // The armature set here (where it differs from what the previous file gave) is kept for
    // each joint of the same name (a reload, or the same robot with the other root); other
    // joints take the new file's.
    const VectorXd file_armature = m.armature;
    if (model_)
      for (const JointIndex& j : m.joint_indices())
        if (model_->has_joint(j.name)) {
          const JointIndex old = model_->joint_index(j.name);
          const auto set_here = model_->armature.segment(old.idx_v, old.nv);
          if (old.nv == j.nv && set_here != file_armature_.segment(old.idx_v, old.nv))
            m.armature.segment(j.idx_v, j.nv) = set_here;
        }
    if (model_ && (m.nq != model_->nq || m.nv != model_->nv) && !frame_outputs_.empty())
      throw Error("the new model has other sizes than the one the frame signals were made for", name() + ".urdf",
                  "create a new RobotDynamics entity for another robot");
    model_ = std::make_unique<Model>(std::move(m));
    armature_ = model_->armature;
    file_armature_ = file_armature;
    data_ = std::make_unique<Data>(*model_);
    kin_ = std::make_unique<Data>(*model_);
    zero_v_ = VectorXd::Zero(model_->nv);
    const Eigen::Index nq = model_->nq, nv = model_->nv;
    q_.set_shape({nq, 1});
    v_.set_shape({nv, 1});
    dv_.set_shape({nv, 1});
    // Defaults only where nothing is plugged: reloading must not cut the wiring. A plug
    // of the wrong size for the new model is undone with a message.
    std::string misfit;
    auto defaults = [&](InputBase& in, const VectorXd& value) {
      if (in.plugged() && in.source()->shape().known() && !(in.source()->shape() == in.shape())) {
        misfit += " " + in.source()->path() + " (" + in.source()->describe_type() + ") -> " + in.path() + " (" +
                  in.describe_type() + ");";
        graph().unplug(in);
      }
      if (!in.plugged()) in.set_constant(Value(value));
    };
    defaults(q_, neutral(*model_));
    defaults(v_, VectorXd::Zero(nv));
    defaults(dv_, VectorXd::Zero(nv));
    if (!misfit.empty())
      throw Error("the model is loaded, but these plugs no longer fit its sizes and were undone:" + misfit,
                  name() + ".urdf", "plug sources of the new sizes");
    M_.set_shape({nv, nv});
    for (auto* s : {&b_, &g_, &tau_}) s->set_shape({nv, 1});
    com_.set_shape({3, 1});
    com_drift_.set_shape({3, 1});
    Jcom_.set_shape({3, nv});
    Ag_.set_shape({6, nv});
    hg_.set_shape({6, 1});
    dAg_v_.set_shape({6, 1});
  }

  void add_frame_signals(const std::string& frame) {
    const Model& m = model();
    if (!m.has_frame(frame))
      throw Error("the model has no frame '" + frame + "'", name() + ":add_frame", "see " + name() + ":frames()");
    const int id = m.frame_id(frame);
    auto& placement = add_output<MatrixXd>(frame + "_placement", "4x4 pose of " + frame + " in the world",
                                           [this, id](MatrixXd& out, Tick t) {
                                             kinematics_(t);
                                             const Transform& T = kin_->oMf[static_cast<std::size_t>(id)];
                                             out.setIdentity(4, 4);
                                             out.topLeftCorner<3, 3>() = T.R;
                                             out.topRightCorner<3, 1>() = T.p;
                                           });
    auto& jacobian = add_output<MatrixXd>(frame + "_J", "6 x nv Jacobian of " + frame + " (linear; angular), world axes",
                                          [this, id](MatrixXd& out, Tick t) {
                                            kinematics_(t);
                                            out.setZero(6, model_->nv);
                                            frame_jacobian(*model_, *kin_, id, ReferenceFrame::local_world_aligned, out);
                                          });
    auto& drift = add_output<VectorXd>(frame + "_dJv", "dJ/dt v of " + frame + " (linear; angular), world axes",
                                       [this, id](VectorXd& out, Tick t) {
                                         const Motion a = frame_jacobian_drift(*model_, *kin_, q_(t), v_(t), id,
                                                                               ReferenceFrame::local_world_aligned);
                                         out.resize(6);
                                         out << a.lin, a.ang;
                                       });
    placement.depends_on({&q_});
    jacobian.depends_on({&q_});
    drift.depends_on({&q_, &v_});
    placement.set_shape({4, 4});
    jacobian.set_shape({6, m.nv});
    drift.set_shape({6, 1});
    frame_outputs_.push_back(&placement);
  }

  std::string urdf_;
  bool free_flyer_ = true;
  bool strict_inertia_ = false;
  VectorXd armature_;       // mirrors model_->armature
  VectorXd file_armature_;  // what the loaded file gave (Drake's transmissions, else 0)
  std::unique_ptr<Model> model_;
  std::unique_ptr<Data> data_, kin_;
  VectorXd zero_v_;  // nv zeros, for algorithms whose result does not depend on v
  std::vector<OutputBase*> frame_outputs_;

  Input<VectorXd>& q_ = add_input<VectorXd>("q", "configuration");
  Input<VectorXd>& v_ = add_input<VectorXd>("v", "velocity (default 0)");
  Input<VectorXd>& dv_ = add_input<VectorXd>("dv", "acceleration (default 0), for tau");
  // The shared kinematics pass of the frame signals (its value: a count of passes).
  Output<std::int64_t>& kinematics_ = add_shared_computation(
      "kinematics", "forward kinematics and joint Jacobians at q (shared by the frame signals)", [this](Tick t) {
        compute_joint_jacobians(model(), *kin_, q_(t));
        update_frame_placements(*model_, *kin_);
      });
  Output<MatrixXd>& M_ = add_output<MatrixXd>("M", "joint-space inertia matrix (CRBA)", [this](MatrixXd& out, Tick t) {
    out = crba(model(), dyn(), q_(t));
  });
  Output<VectorXd>& b_ = add_output<VectorXd>("b", "nonlinear effects C(q, v) v + g(q)", [this](VectorXd& out, Tick t) {
    out = nonlinear_effects(model(), dyn(), q_(t), v_(t));
  });
  Output<VectorXd>& g_ = add_output<VectorXd>("g", "generalized gravity g(q)", [this](VectorXd& out, Tick t) {
    out = generalized_gravity(model(), dyn(), q_(t));
  });
  Output<VectorXd>& tau_ = add_output<VectorXd>("tau", "inverse dynamics M dv + b (RNEA)", [this](VectorXd& out, Tick t) {
    out = rnea(model(), dyn(), q_(t), v_(t), dv_(t));
  });
  Output<VectorXd>& com_ = add_output<VectorXd>("com", "centre of mass in the world", [this](VectorXd& out, Tick t) {
    out = center_of_mass(model(), dyn(), q_(t));
  });
  Output<MatrixXd>& Jcom_ = add_output<MatrixXd>("Jcom", "3 x nv Jacobian of the centre of mass", [this](MatrixXd& out, Tick t) {
    out = jacobian_center_of_mass(model(), dyn(), q_(t));
  });
  Output<VectorXd>& com_drift_ = add_output<VectorXd>("com_drift", "dJcom/dt v", [this](VectorXd& out, Tick t) {
    out = center_of_mass_drift(model(), dyn(), q_(t), v_(t));
  });
  Output<MatrixXd>& Ag_ = add_output<MatrixXd>("Ag", "6 x nv centroidal momentum matrix (linear; angular)",
                                               [this](MatrixXd& out, Tick t) {
                                                 // Ag does not depend on v: pass zeros, read only q
                                                 out = centroidal_momentum_matrix(model(), dyn(), q_(t), zero_v_);
                                               });
  // Ag v from the cached Ag: no second pass over the tree when both are read.
  Output<VectorXd>& hg_ = add_output<VectorXd>("hg", "centroidal momentum Ag v (linear; angular)", [this](VectorXd& out, Tick t) {
    out.noalias() = Ag_(t) * v_(t);
  });
  Output<VectorXd>& dAg_v_ = add_output<VectorXd>("dAg_v", "centroidal momentum drift dAg/dt v", [this](VectorXd& out, Tick t) {
    const Force& f = centroidal_momentum_drift(model(), dyn(), q_(t), v_(t));
    out.resize(6);
    out << f.lin, f.ang;
  });
  Output<double>& T_ = add_output<double>("kinetic_energy", "1/2 v' M v [J]", [this](double& out, Tick t) {
    out = kinetic_energy(model(), dyn(), q_(t), v_(t));
  });
  Output<double>& V_ = add_output<double>("potential_energy", "gravity potential energy [J]", [this](double& out, Tick t) {
    out = potential_energy(model(), dyn(), q_(t));
  });
};

}  // namespace

void register_robot_dynamics(EntityFactory& factory) {
  factory.add<RobotDynamics>("RobotDynamics", "robot model (URDF) and rigid-body dynamics signals");
}

}  // namespace sotvsa::dynamics
