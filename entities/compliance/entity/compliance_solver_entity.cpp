// ComplianceSolver: operational-space inverse compliance as an entity wrapping
// compliance::ComplianceSolver (see ../math/compliance_solver.hpp for the math).
//
// Configure, then run. Parameters na, nv (0: na + 6, a free flyer) and ns (support rows:
// 6 for one flat foot, 12 for two, 0 for a fixed base) fix the sizes; then
// add_task(name, size), in priority order (highest first), adds the inputs
//   <name>_J          task Jacobian (size x nv), the same point and axes as the reference
//   <name>_gamma_ref  task compliance reference: size x size, or its vech (upper triangle
//                     column by column) as a column of size (size+1)/2 entries
// and the outputs <name>_gamma (the compliance achieved, size x size), <name>_error (per
// axis, the diagonal of gamma - gamma*) and <name>_relative_error (the same over gamma*).
// Inputs support_J (ns x nv) and the outputs Gamma (na), K = 1/Gamma (na: what the joint
// MPCs' K_ref take), misses (how many task axes are off their reference by more than
// miss_tolerance) and fault. diagnosis() says, for each missed axis, by how much, whether
// it is out of the actuators' reach, and which joints at their bounds limit it
// (../math/compliance_misses.hpp). One solve per tick, run by whichever output is read first.
//
// A 6-D task is scaled by T = diag(I3, L I3), L = length_scale, so that its entries are
// commensurable (compliance.md sec. 7); set_task_weights(name, W) sets element-wise weights
// (0: don't care). A size mismatch of an input is an error that names the signal and both
// sizes; a non-finite input or an under-constrained support raises `fault`, keeps the last
// good Gamma, and `diagnosis()` says why.
#include "compliance_entities.hpp"

#include "compliance/math/compliance_solver.hpp"
#include "compliance/math/task_vech.hpp"
#include "held_stiffness.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace sotvsa::compliance {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

std::string shape_text(Eigen::Index r, Eigen::Index c) { return std::to_string(r) + "x" + std::to_string(c); }

class ComplianceSolverEntity final : public Entity {
public:
  ComplianceSolverEntity(Graph& g, std::string name)
      : Entity(g, std::move(name), "ComplianceSolver",
               "joint compliances Gamma (and K = 1/Gamma) from task compliance references in priority order") {
    const auto sizes_fixed = [this](const std::int64_t&) {
      if (!tasks_.empty())
        throw Error("the sizes are fixed once tasks exist", this->name(), "create a new ComplianceSolver for other sizes");
    };
    add_parameter("na", na_, "actuated joints", [sizes_fixed](const std::int64_t& n) {
      sizes_fixed(n);
      if (n < 1) throw Error("na must be >= 1");
    }, [this] { configure(); });
    add_parameter("nv", nv_, "velocity dimension (0: na + 6, a free flyer)", [sizes_fixed](const std::int64_t& n) {
      sizes_fixed(n);
      if (n < 0) throw Error("nv must be >= 0");
    }, [this] { configure(); });
    add_parameter("ns", ns_, "support rows of support_J (6: one flat foot, 12: two, 0: fixed base)",
                  [sizes_fixed](const std::int64_t& n) {
                    sizes_fixed(n);
                    if (n < 0) throw Error("ns must be >= 0");
                  }, [this] { configure(); });
    add_parameter("bounded", bounded_, "keep Gamma in [1/K_max, 1/K_min] (cascade of box QPs); false: plain hierarchy",
                  {}, [this] { configure(); });
    add_parameter("damping", damping_, "unbounded hierarchy: damping of every level's step (>= 0)",
                  [](const double& d) {
                    if (!(d >= 0 && std::isfinite(d))) throw Error("damping must be finite and >= 0");
                  }, [this] { configure(); });
    add_parameter("length_scale", length_scale_, "L of the 6-D task scaling diag(I3, L I3) [m] (sole length: 0.2)",
                  [](const double& l) {
                    if (!(l > 0 && std::isfinite(l))) throw Error("length_scale must be finite and > 0");
                  }, [this] { configure(); });
    add_parameter("K_min", K_min_, "lowest joint stiffness [N m/rad]: one value or na values", {},
                  [this] { configure(); });
    add_parameter("K_max", K_max_, "highest joint stiffness [N m/rad]: one value or na values", {},
                  [this] { configure(); });
    add_parameter("Gamma_ref", Gamma_ref_,
                  "compliance the free directions stay near [rad/(N m)]: one value, na values, or none (mid-range)", {},
                  [this] { configure(); });
    add_parameter("actuators", actuators_,
                  "one actuator per joint, space separated (\"AwAS\", \"MACCEPA\", \"SEA\", default parameters), or \"\": "
                  "K is then also kept where the MPC's barrier lets each spring hold it, and deflection_max defaults to "
                  "the deflection's free zone",
                  {}, [this] { configure(); });
    add_parameter("barrier_margin", barrier_margin_,
                  "with actuators: the MPC's barrier margin, a fraction of each spring range (< 0: the MPC's default)", {},
                  [this] { configure(); });
    add_parameter("deflection_max", deflection_max_,
                  "the springs' deflection limit [rad], one value or na (inf: none): K >= |tau_ref| / deflection_max; with "
                  "actuators, the model's exact K >= (|tau_ref| - c) / s, its torque at the limit c + s K",
                  {}, [this] { configure(); });
    add_parameter("miss_tolerance", miss_tolerance_,
                  "relative: a task axis further than this from its reference is a miss (misses, diagnosis())",
                  [](const double& t) {
                    if (!(t >= 0 && std::isfinite(t))) throw Error("miss_tolerance must be finite and >= 0");
                  }, [this] { configure(); });
    add_parameter("weak_joint_threshold", weak_joint_threshold_,
                  "one support: a joint whose reach on a task is below this fraction of the task's strongest "
                  "joint's does not take part in it (0: every joint; docs/compliance.md sec. 13)",
                  [](const double& t) {
                    if (!(t >= 0 && t < 1)) throw Error("weak_joint_threshold must be in [0, 1), got " + std::to_string(t));
                  }, [this] { configure(); });
    add_typed_command("add_task", "add a task (lowest priority so far): inputs <name>_J, <name>_gamma_ref; output <name>_gamma",
                      {{"name", "task name"}, {"size", "task dimension m (6 for a foot)"}},
                      [this](const std::string& task_name, std::int64_t size) { add_task(task_name, size); });
    add_typed_command("set_task_weights", "element-wise weights of a task's compliance entries (m x m, symmetric, >= 0; 0: don't care)",
                {{"name", "task name"}, {"weights", "m x m weights"}},
                [this](const std::string& task_name, const MatrixXd& w) {
                  Task& t = task(task_name);
                  if (w.rows() != t.m || w.cols() != t.m)
                    throw Error("weights of task '" + t.name + "' are " + shape_text(t.m, t.m) + ", got " +
                                    shape_text(w.rows(), w.cols()),
                                this->name() + ":set_task_weights");
                  const MatrixXd old = t.weights;
                  t.weights = w;
                  try {
                    configure();
                  } catch (...) {
                    t.weights = old;
                    throw;
                  }
                });
    add_typed_command("diagnosis", "what the last solve said (ok, or why Gamma is held) and each task axis it missed",
                      [this] { return diagnosis(); });
    Gamma_.set_shape({-1, 1});
  }

private:
  // Out of line: inlined into the command's lambda, GCC 12 warns (falsely) -Wfree-nonheap-object
  // on the Value it returns.
  [[gnu::noinline]] std::string diagnosis() const {
    if (!solver_) return "not configured: set na, add tasks";
    std::string text = describe(solver_->status());
    if (!solver_->hyperstatic_converged()) {
      text += "; double support: the solve stopped at its iteration cap before a first-order point "
              "(the reference converges slowly): Gamma is its best iterate";
    }
    if (unphysical_joint_ >= 0) {
      text += "; joint " + std::to_string(unphysical_joint_) +
              " (0-based) has Gamma <= 0, no stiffness: K is NaN there (free); use bounded = true";
    }
    const ComplianceMisses& m = solver_->misses();
    if (m.misses() > 0) {
      std::vector<std::string> names;
      for (const auto& t : tasks_) names.push_back(t->name);
      text += "; " + std::to_string(m.misses()) + " task axes missed (beyond " +
              std::to_string(static_cast<int>(100 * miss_tolerance_ + 0.5)) + " %; joints 0-based):\n" + m.describe(names);
    }
    return text;
  }

  struct Task {
    std::string name;
    std::int64_t m;
    MatrixXd weights;
    Input<MatrixXd>* J = nullptr;
    Input<MatrixXd>* gamma_ref = nullptr;
    Output<MatrixXd>* gamma = nullptr;
    Output<VectorXd>* error = nullptr;
    Output<VectorXd>* relative_error = nullptr;
    MatrixXd reference;  // m x m, the input as a matrix
  };

  std::int64_t nv() const { return nv_ > 0 ? nv_ : na_ + 6; }

  Task& task(const std::string& name) {
    for (auto& t : tasks_)
      if (t->name == name) return *t;
    throw Error("no task '" + name + "'", this->name(), "add_task(\"" + name + "\", size) first");
  }

  void add_task(const std::string& name, std::int64_t m) {
    if (na_ < 1) throw Error("set na (and nv, ns) before adding tasks", this->name() + ":add_task");
    if (m < 1 || m > 64) throw Error("a task's size must be in [1, 64], got " + std::to_string(m), this->name() + ":add_task");
    for (const auto& t : tasks_)
      if (t->name == name) throw Error("a task '" + name + "' exists", this->name() + ":add_task");
    auto t = std::make_unique<Task>();
    t->name = name;
    t->m = m;
    t->weights = MatrixXd::Ones(m, m);
    t->reference = MatrixXd::Zero(m, m);
    t->J = &add_input<MatrixXd>(name + "_J", "Jacobian of task " + name + " (" + std::to_string(m) + " x nv)");
    t->gamma_ref = &add_input<MatrixXd>(name + "_gamma_ref", "compliance reference of task " + name + " (" +
                                                                 std::to_string(m) + "x" + std::to_string(m) + " or its vech)");
    t->J->set_shape({m, nv()});
    const std::size_t index = tasks_.size();
    t->gamma = &add_output<MatrixXd>(name + "_gamma", "compliance achieved for task " + name + " (m x m)",
                                     [this, index](MatrixXd& out, Tick tick) {
                                       Gamma_(tick);
                                       out = solver_->achieved(static_cast<int>(index));
                                     });
    t->gamma->set_shape({m, m});
    t->error = &add_output<VectorXd>(name + "_error", "per axis, achieved - reference compliance of task " + name +
                                                          " (the diagonal of gamma - gamma*, m)",
                                     [this, index](VectorXd& out, Tick tick) {
                                       Gamma_(tick);
                                       out = solver_->misses().error(index);
                                     });
    t->error->set_shape({m, 1});
    t->relative_error = &add_output<VectorXd>(
        name + "_relative_error", "per axis, (achieved - reference) / reference of task " + name + " (m; +-inf: reference 0)",
        [this, index](VectorXd& out, Tick tick) {
          Gamma_(tick);
          out = solver_->misses().relative_error(index);
        });
    t->relative_error->set_shape({m, 1});
    tasks_.push_back(std::move(t));
    configure();  // the bounds and reference are already valid, so this does not throw
  }

  // (Re)build the math solver from the parameters: sizes, tasks, bounds, reference.
  void configure() {
    const std::int64_t nvv = nv();
    support_J_.set_shape({ns_, nvv});
    for (auto& t : tasks_) t->J->set_shape({t->m, nvv});
    const auto per_joint = [this](const VectorXd& v, const std::string& what) -> VectorXd {
      if (v.size() == 1) return VectorXd::Constant(na_, v[0]);
      if (v.size() == na_) return v;
      throw Error(what + " has " + std::to_string(v.size()) + " entries, give 1 or na = " + std::to_string(na_), name() + "." + what);
    };
    if (na_ >= 1) {  // refuse bad per-joint values at once, even before any task exists
      per_joint(K_min_, "K_min");
      per_joint(K_max_, "K_max");
      if (Gamma_ref_.size() != 0) per_joint(Gamma_ref_, "Gamma_ref");
      if (nvv < na_) throw Error("nv (" + std::to_string(nvv) + ") must be >= na (" + std::to_string(na_) + ")", name() + ".nv");
    }
    if (na_ < 1 || tasks_.empty()) {
      solver_.reset();
      touch_parameters();
      return;
    }
    try {
      std::vector<TaskVech> vech;
      for (const auto& t : tasks_) {
        const VectorXd scale = t->m == 6 ? six_d_scaling(length_scale_) : VectorXd::Ones(t->m);
        vech.emplace_back(static_cast<int>(t->m), scale, t->weights);
      }
      ComplianceSettings s;
      s.bounded = bounded_;
      s.damping = damping_;
      s.misses.tolerance = miss_tolerance_;
      s.weak_joint_threshold = weak_joint_threshold_;
      auto solver = std::make_unique<ComplianceSolver>(static_cast<int>(nvv), static_cast<int>(na_), static_cast<int>(ns_),
                                                       std::move(vech), s);
      VectorXd K_min = per_joint(K_min_, "K_min"), K_max = per_joint(K_max_, "K_max");
      VectorXd deflection = per_joint(deflection_max_, "deflection_max");
      VectorXd limit_offset = VectorXd::Zero(na_), limit_slope = deflection;
      hold_in_barrier(K_min, K_max, deflection, limit_offset, limit_slope);
      solver->set_stiffness_range(K_min, K_max);
      solver->set_torque_at_deflection_limit(limit_offset, limit_slope);
      if (Gamma_ref_.size() == 0) solver->set_reference(0.5 * (solver->lower_bound() + solver->upper_bound()));
      else solver->set_reference(per_joint(Gamma_ref_, "Gamma_ref"));
      solver_ = std::move(solver);
    } catch (const std::invalid_argument& e) {
      throw Error(e.what(), name(), "check the parameters");
    }
    tau_ref_.set_shape({na_, 1});
    tau_ref_.set_default(VectorXd(VectorXd::Zero(na_)));
    J_ptrs_.assign(tasks_.size(), nullptr);
    ref_ptrs_.assign(tasks_.size(), nullptr);
    Gamma_.set_shape({na_, 1});
    K_.set_shape({na_, 1});
    touch_parameters();
  }

  // The input's value must have the size its signal promised; say which and what.
  void check_size(const SignalBase& s, const MatrixXd& value, Eigen::Index rows, Eigen::Index cols) const {
    if (value.rows() != rows || value.cols() != cols)
      throw Error(s.path() + " is " + shape_text(value.rows(), value.cols()) + ", it must be " + shape_text(rows, cols),
                  s.path(), "plug or set a value of that size");
  }

  void solve(VectorXd& out, Tick t) {
    if (!solver_) throw Error("not configured", name(), "set " + name() + ".na and add_task(name, size) first");
    ++solves_;
    const MatrixXd& JS = support_J_(t);
    check_size(support_J_, JS, ns_, nv());
    for (std::size_t k = 0; k < tasks_.size(); ++k) {
      Task& task = *tasks_[k];
      const MatrixXd& J = (*task.J)(t);
      check_size(*task.J, J, task.m, nv());
      const MatrixXd& g = (*task.gamma_ref)(t);
      const Eigen::Index m = task.m, n_vech = m * (m + 1) / 2;
      if (g.rows() == m && g.cols() == m) {
        task.reference = g;
      } else if (g.rows() == n_vech && g.cols() == 1) {
        Eigen::Index r = 0;
        for (Eigen::Index b = 0; b < m; ++b)
          for (Eigen::Index a = 0; a <= b; ++a) task.reference(a, b) = task.reference(b, a) = g(r++, 0);
      } else {
        throw Error(task.gamma_ref->path() + " is " + shape_text(g.rows(), g.cols()) + ", it must be " + shape_text(m, m) +
                        " or its vech (" + shape_text(n_vech, 1) + ")",
                    task.gamma_ref->path(), "plug or set a value of that size");
      }
      J_ptrs_[k] = &J;
      ref_ptrs_[k] = &task.reference;
    }
    const VectorXd& tau = tau_ref_(t);
    const ComplianceStatus s = solver_->solve(JS, J_ptrs_, ref_ptrs_, &tau);
    fault_value_ = !(s == ComplianceStatus::ok || s == ComplianceStatus::not_optimal);
    out = solver_->compliance();  // the last good one when the solve failed
  }

  // With actuators: [K_min, K_max] narrowed to what each spring holds inside the MPC's
  // barrier, the deflection limit to its free zone, and the torque bound the model's exact
  // one, its torque at that limit offset + slope K (held_stiffness.hpp; without actuators
  // the linear spring's 0 + deflection K).
  void hold_in_barrier(VectorXd& K_min, VectorXd& K_max, VectorXd& deflection, VectorXd& limit_offset,
                       VectorXd& limit_slope) const {
    if (actuators_.empty()) return;
    std::vector<std::string> names;
    for (std::size_t i = 0; i < actuators_.size();) {
      const std::size_t b = actuators_.find_first_not_of(' ', i);
      if (b == std::string::npos) break;
      const std::size_t e = std::min(actuators_.find(' ', b), actuators_.size());
      names.push_back(actuators_.substr(b, e - b));
      i = e;
    }
    if (static_cast<std::int64_t>(names.size()) != na_)
      throw Error("actuators gives " + std::to_string(names.size()) + " models, the solver has na = " + std::to_string(na_),
                  name() + ".actuators", "give one model per joint, space separated");
    for (std::int64_t j = 0; j < na_; ++j) {
      std::unique_ptr<vsa::ActuatorModel> model;
      try {
        model = default_actuator_model(names[static_cast<std::size_t>(j)]);
      } catch (const std::invalid_argument& e) {
        throw Error(std::string(e.what()) + " for joint " + std::to_string(j), name() + ".actuators", "fix the name");
      }
      const HeldStiffness h = held_stiffness(*model, barrier_margin_);
      K_min[j] = std::max(K_min[j], h.K_min);
      K_max[j] = std::min(K_max[j], h.K_max);
      if (!(K_min[j] <= K_max[j]))
        throw Error("joint " + std::to_string(j) + " (" + names[static_cast<std::size_t>(j)] + ") holds K in [" +
                        std::to_string(h.K_min) + ", " + std::to_string(h.K_max) + "] inside its barrier, outside K_min..K_max",
                    name() + ".actuators", "widen K_min / K_max or lower barrier_margin");
      deflection[j] = std::min(deflection[j], h.deflection_max);
      try {
        const TorqueAtDeflection c = torque_at_deflection(*model, deflection[j]);
        limit_offset[j] = c.offset;
        limit_slope[j] = c.slope;
      } catch (const std::invalid_argument& e) {
        throw Error(std::string(e.what()) + " (joint " + std::to_string(j) + ")", name() + ".actuators", "fix the model");
      }
    }
  }

  std::int64_t na_ = 0, nv_ = 0, ns_ = 6;
  bool bounded_ = true;
  double damping_ = 0, length_scale_ = 0.2, miss_tolerance_ = 0.1, barrier_margin_ = -1, weak_joint_threshold_ = 0;
  std::string actuators_;
  VectorXd deflection_max_ = VectorXd::Constant(1, std::numeric_limits<double>::infinity());
  VectorXd K_min_ = VectorXd::Constant(1, 1.0), K_max_ = VectorXd::Constant(1, 1e6), Gamma_ref_;
  std::vector<std::unique_ptr<Task>> tasks_;
  std::unique_ptr<ComplianceSolver> solver_;
  std::vector<const MatrixXd*> J_ptrs_, ref_ptrs_;
  bool fault_value_ = false;

  Input<MatrixXd>& support_J_ = add_input<MatrixXd>("support_J", "stacked support Jacobian J_S (ns x nv)");
  Input<VectorXd>& tau_ref_ = add_input<VectorXd>(
      "tau_ref", "joint torques the springs carry [N m] (na; default 0): K >= |tau_ref| / deflection_max (with actuators "
      "the model's exact bound, deflection_max)");
  Output<VectorXd>& Gamma_ = add_output<VectorXd>("Gamma", "joint compliances [rad/(N m)] (na)",
                                                  [this](VectorXd& out, Tick t) { solve(out, t); });
  // K = 1/Gamma where that is a stiffness. An unbounded solve can return Gamma <= 0 (no
  // spring has a negative compliance) and Gamma = 0 with K_max = inf means "locked": a
  // joint MPC would take a negative K as a target, and an infinite one as "free". Such a
  // joint gets NaN (the MPC's free stiffness) and raises `fault`; diagnosis() names it.
  Output<VectorXd>& K_ = add_output<VectorXd>(
      "K", "joint stiffnesses 1/Gamma [N m/rad] (na), for the MPCs' K_ref; NaN (free) where Gamma <= 0",
      [this](VectorXd& out, Tick t) {
        const VectorXd& gamma = Gamma_(t);
        out.resize(gamma.size());  // no-op once the size is settled
        unphysical_joint_ = -1;
        for (Eigen::Index j = 0; j < gamma.size(); ++j) {
          const double k = 1.0 / gamma[j];
          const bool stiffness = gamma[j] > 0.0 && std::isfinite(k);
          out[j] = stiffness ? k : std::numeric_limits<double>::quiet_NaN();
          if (!stiffness && unphysical_joint_ < 0) unphysical_joint_ = j;
        }
      });
  Output<bool>& fault_ = add_output<bool>(
      "fault", "true: the last solve failed and Gamma is held, or some Gamma <= 0 (see diagnosis())",
      [this](bool& out, Tick t) {
        K_(t);
        out = fault_value_ || unphysical_joint_ >= 0;
      });
  Output<std::int64_t>& misses_ = add_output<std::int64_t>(
      "misses", "task axes off their reference by more than miss_tolerance in the last good solve (diagnosis())",
      [this](std::int64_t& n, Tick t) {
        Gamma_(t);
        n = solver_->misses().misses();
      });
  Eigen::Index unphysical_joint_ = -1;  // the first joint whose Gamma is no stiffness, or -1
  std::int64_t solves_ = 0;
  Output<std::int64_t>& solve_count_ = add_output_of(
      Gamma_, "solves", "how many solves ran (each update of Gamma is one; at the entity's period)", solves_);
};

}  // namespace

void register_compliance_solver(EntityFactory& factory) {
  factory.add<ComplianceSolverEntity>("ComplianceSolver",
                                      "joint compliances and stiffnesses from task compliance references (paper sec. II-C)");
}

}  // namespace sotvsa::compliance
