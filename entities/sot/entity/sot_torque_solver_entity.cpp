// SotTorqueSolver: the whole-body torque stage as an entity, wrapping
// sot::WholeBodyInverseDynamics (contact-consistent dynamics + strict task hierarchy).
//
// Configuration (allocates): set `nv` (and `free_flyer`: na = nv - 6, or nv for a fixed
// base), then call add_contact(name, rows) for each rigid support and add_task(name, rows)
// for each task in priority order (first = highest). A contact makes inputs <name>_J
// (rows x nv) and <name>_drift (rows, Jdot qd; default 0), stacked in the order added, and
// the parameter <name>_active (default true: a support that leaves the ground, as a foot in
// a jump's flight, is switched off with <name>_active = false; its rows of J_S and drift
// are then zero, so it constrains nothing and its force in f is 0; the sizes stay); a
// task makes <name>_J, <name>_drift (default 0), <name>_ddx_ref (the desired task
// acceleration, default 0), the parameters <name>_damping (fixed) and <name>_damping_max,
// <name>_damping_threshold (variable, near singularities) and the outputs <name>_ddx
// (achieved) and <name>_residual (|ddx_ref - ddx|), and <name>_active (default true; false
// drops the task: its J is taken as 0, so it uses no freedom and adds no torque, as the
// CoM task must in flight, where no torque moves the CoM and G = J B is rounding noise).
// Running (allocates nothing): inputs M and b (as RobotDynamics outputs them); outputs tau
// (na), qdd (nv), f (the stacked contact forces ON the robot) and fault. One solve per
// tick, run by whichever output is read first. A solve that fails (M not positive
// definite, a non-finite input) keeps the last good outputs and raises `fault`.
// blend(T) (both modes): from the next solve on, tau goes from its value at the call to the
// solves' over T seconds (a smoothstep), so that a switch of contacts or tasks made with it
// has no torque step (the jump's take-off, docs/hqp.md sec. 6.11).
//
// Constrained mode (`constrained = true`, set before any contact or task; off by default,
// and then nothing of it exists): the stage is ConstrainedInverseDynamics on the
// hierarchical QP (docs/hqp.md sec. 6): every contact is a 6-D sole with a wrench cone
// (parameters friction, sole_length, sole_width, sole_center_x, sole_center_y,
// min_normal_force; input <contact>_placement for its orientation, default identity, and
// <contact>_max_normal_force, f_z's upper bound, default +inf: ramped to 0 before a release),
// `torque_limit` (na values, |tau_j| <= limit_j), inputs `torque_lower`, `torque_upper`
// (na values each, default empty: none; time-varying bounds, e.g. what the actuators reach
// within the stage's latency, VsaActuatorArray.torque_lower/upper, intersected with
// torque_limit), add_inequality(name, rows) for a task
// given as bounds (inputs <name>_J, _drift, _lower, _upper), outputs `status` (0 optimal,
// 1 infeasible: the least-violating torque, 2 iteration cap) and `active_constraints`;
// `torque_rate` (N m/s; one value for every joint or na values; default kDefaultTorqueRate,
// {} or inf: off): a level of its own below the cones and above every task keeps each
// joint's torque within rate x (time since the last solve) of the last solve's, so a bound
// that activates makes no step (`torque_rate_trigger`: "on_change", from an active-set
// change or a sole's release until the exact optimum is one step away, or "always";
// docs/hqp.md sec. 6.14); outputs `torque_rate_binding` (joints at that bound) and
// `active_set_changes` (solves whose exact optimum's active set changed);
// diagnosis() names the active constraints and the failing level.
#include "sot_entities.hpp"
#include "word_parameter.hpp"

#include "sot/math/constrained_inverse_dynamics.hpp"
#include "sot/math/whole_body_inverse_dynamics.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <cmath>
#include <deque>
#include <limits>
#include <memory>

namespace sotvsa::sot {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// The torque-rate level's default [N m/s]: 9.4 N m per 1 kHz tick, the step an AwAS at mid
// stiffness follows from rest (docs/hqp.md sec. 6.12's step bound; the MACCEPA knee's 3.1
// N m, as the default for every joint, tips the 152 N push: sec. 6.14).
constexpr double kDefaultTorqueRate = 9400.0;

std::string size_text(Eigen::Index rows, Eigen::Index cols) { return std::to_string(rows) + " x " + std::to_string(cols); }

class SotTorqueSolver final : public Entity {
public:
  SotTorqueSolver(Graph& g, std::string name)
      : Entity(g, std::move(name), "SotTorqueSolver",
               "whole-body torques from a strict hierarchy of acceleration tasks on rigid supports") {
    add_parameter("nv", nv_, "number of velocities (set it first; RobotDynamics:nv())",
                  [this](const std::int64_t& n) {
                    if (n < 1) throw Error("nv must be >= 1", "SotTorqueSolver.nv");
                    if (!contacts_.empty() || !tasks_.empty())
                      throw Error("nv cannot change once contacts or tasks exist", "SotTorqueSolver.nv",
                                  "create a new SotTorqueSolver for another robot");
                  },
                  [this] { configure(); });
    add_parameter("free_flyer", free_flyer_, "floating base: the first 6 velocities are not actuated (na = nv - 6)",
                  [this](const bool&) {
                    if (!contacts_.empty() || !tasks_.empty())
                      throw Error("free_flyer cannot change once contacts or tasks exist", "SotTorqueSolver.free_flyer");
                  },
                  [this] { configure(); });
    add_parameter("metric", metric_,
                  "which torque realises the task accelerations: \"moore_penrose\" (min |tau|) or "
                  "\"support_consistent\" (min tau' Phi tau: no internal torques)",
                  one_of("SotTorqueSolver.metric", {"moore_penrose", "support_consistent"}), [this] { configure(); });
    add_parameter("rank_threshold", rank_threshold_,
                  "singular values of a projected task below this times |G_i| count as zero (absolute per task)",
                  [](const double& e) {
                    if (!(e >= 0 && std::isfinite(e))) throw Error("rank_threshold must be finite and >= 0", "SotTorqueSolver.rank_threshold");
                  },
                  [this] { configure(); });
    add_parameter("constrained", constrained_,
                  "whole-body stage on the hierarchical QP with wrench cones and torque limits (set it before any "
                  "contact or task; adds parameters friction, sole_*, min_normal_force, torque_limit, regularisation, "
                  "the command add_inequality and the outputs status, active_constraints)",
                  [this](const bool&) {
                    if (!contacts_.empty() || !tasks_.empty())
                      throw Error("constrained cannot change once contacts or tasks exist", "SotTorqueSolver.constrained",
                                  "set it right after nv, or create a new SotTorqueSolver");
                  },
                  [this] {
                    if (constrained_) add_constrained_interface();
                    configure();
                  });
    add_typed_command("add_contact", "add a rigid support: inputs <name>_J (rows x nv) and <name>_drift (rows)",
                      {{"name", "support name (e.g. \"r_sole\")"}, {"rows", "constraint rows (6 for a flat foot)"}},
                      [this](const std::string& support, std::int64_t rows) { add_contact(support, rows); });
    add_typed_command("add_task", "add a task below the others: inputs <name>_J, <name>_drift, <name>_ddx_ref, "
                                  "parameter <name>_damping, outputs <name>_ddx, <name>_residual",
                      {{"name", "task name (e.g. \"com\")"}, {"rows", "task dimension"}},
                      [this](const std::string& task, std::int64_t rows) { add_task(task, rows); });
    add_typed_command("add_inequality", "add a task given as bounds below the others: lower <= J qdd + drift <= upper "
                                        "(inputs <name>_J, <name>_drift, <name>_lower, <name>_upper; outputs <name>_ddx, "
                                        "<name>_residual)",
                      {{"name", "task name (e.g. \"knee_limit\")"}, {"rows", "task dimension"}},
                      [this](const std::string& task, std::int64_t rows) {
                        if (!constrained_)
                          throw Error("add_inequality needs the constrained mode", this->name() + ":add_inequality",
                                      "set " + this->name() + ".constrained = true before adding contacts and tasks");
                        add_task(task, rows, true);
                      });
    add_typed_command("blend", "the torque output goes from its current value to the solves' over the next seconds "
                               "(a smoothstep; qdd and f stay the solves'): a switch of contacts or tasks made with it "
                               "has no torque step (0: end a blend)",
                      {{"seconds", "the blend's duration [s], >= 0"}},
                      [this](double seconds) {
                        if (!(seconds >= 0 && std::isfinite(seconds)))
                          throw Error("blend needs a finite duration >= 0 s", this->name() + ":blend");
                        blend_seconds_ = seconds;
                        blend_from_ = last_tau_;  // same size: no allocation
                        blend_start_ = -1;        // the next solve's tick
                        tau_.set_time_dependent(true);  // the blend moves with time (left on: cheap)
                        touch_parameters();
                      });
    add_typed_command("diagnosis", "why the last solve failed (\"ok\" if it did not)", [this] { return diagnosis(); });
    add_typed_command("tasks", "the task names in priority order", [this] {
      std::string all;
      for (const auto& t : tasks_) all += (all.empty() ? "" : " ") + t.name;
      return all;
    });
    fault_.set_shape({1, 1});
  }

private:
  struct Contact {
    std::string name;
    Eigen::Index rows, offset;
    Input<MatrixXd>* J;
    Input<VectorXd>* drift;
    bool active = true;
    Input<MatrixXd>* placement = nullptr;  // constrained mode: the sole's pose (its rotation)
    Input<VectorXd>* max_force = nullptr;   // constrained mode: the bound f_z <= this (1 value)
  };
  struct Task {
    std::string name;
    Eigen::Index rows;
    Input<MatrixXd>* J;
    Input<VectorXd>* drift;
    Input<VectorXd>* ddx_ref;  // nullptr for a task given as bounds
    Input<VectorXd>* lower = nullptr;
    Input<VectorXd>* upper = nullptr;
    double damping = 0.0;
    double damping_max = 0.0, damping_threshold = 0.0;
    bool active = true;
  };

  Eigen::Index na() const { return free_flyer_ ? nv_ - 6 : nv_; }

  void require_nv(const std::string& where) const {
    if (nv_ < 1) throw Error("nv is not set", name() + ":" + where, "set " + name() + ".nv = robot:nv() first");
    if (na() < 1) throw Error("nv = " + std::to_string(nv_) + " leaves no actuated joint", name() + ".nv");
  }
  void check_new_name(const std::string& n, const std::string& where) const {
    if (n.empty()) throw Error("a name cannot be empty", name() + ":" + where);
    for (const auto& c : contacts_)
      if (c.name == n) throw Error("'" + n + "' is already a contact", name() + ":" + where);
    for (const auto& t : tasks_)
      if (t.name == n) throw Error("'" + n + "' is already a task", name() + ":" + where);
  }

  // The inputs of a block of rows of J qdd + drift (a support's or a task's): J (rows x
  // nv) and the drift (rows, default 0), named n_J and n_drift.
  void add_row_inputs(const std::string& n, const std::string& what, Eigen::Index rows, Input<MatrixXd>*& J,
                      Input<VectorXd>*& drift) {
    J = &add_input<MatrixXd>(n + "_J", "Jacobian of " + what + " " + n + " (" + size_text(rows, nv_) + ")");
    drift = &add_input<VectorXd>(n + "_drift", "Jdot qd of " + what + " " + n + " (default 0)");
    J->set_shape({rows, nv_});
    drift->set_shape({rows, 1});
    drift->set_default(VectorXd(VectorXd::Zero(rows)));
  }

  void add_contact(const std::string& n, std::int64_t rows) {
    require_nv("add_contact");
    check_new_name(n, "add_contact");
    if (rows < 1) throw Error("a contact needs >= 1 row, got " + std::to_string(rows), name() + ":add_contact");
    Contact c{n, rows, contact_rows_, nullptr, nullptr};
    add_row_inputs(n, "support", rows, c.J, c.drift);
    if (constrained_) {
      if (rows != 6)
        throw Error("contact '" + n + "' has " + std::to_string(rows) + " rows; the constrained mode needs 6-row soles "
                    "(one wrench each)", name() + ":add_contact", "add the sole as add_contact(\"" + n + "\", 6)");
      c.placement = &add_input<MatrixXd>(n + "_placement", "4x4 pose of sole " + n + " (its rotation orients the wrench "
                                                           "cone; default identity: a sole flat on level ground)");
      c.placement->set_shape({4, 4});
      c.placement->set_default(MatrixXd(MatrixXd::Identity(4, 4)));
      c.max_force = &add_input<VectorXd>(n + "_max_normal_force",
                                         "upper bound on sole " + n + "'s normal force f_z [N] (1 value; below 0: 0; "
                                         "default +inf: none). Ramped to 0 before " + n + "_active = false, the "
                                         "release changes no force (a take-off without a torque step)");
      c.max_force->set_shape({1, 1});
      c.max_force->set_default(VectorXd(VectorXd::Constant(1, std::numeric_limits<double>::infinity())));
    }
    contacts_.push_back(c);
    add_parameter(n + "_active", contacts_.back().active,
                  "support " + n + " holds (true) or is released (false: its rows constrain nothing, its force is 0)");
    contact_rows_ += rows;
    configure();
  }

  void add_task(const std::string& n, std::int64_t rows, bool bounds = false) {
    const std::string where = bounds ? "add_inequality" : "add_task";
    require_nv(where);
    check_new_name(n, where);
    if (rows < 1) throw Error("a task needs >= 1 row, got " + std::to_string(rows), name() + ":" + where);
    tasks_.push_back(Task{n, rows, nullptr, nullptr, nullptr});
    Task& t = tasks_.back();  // a deque: references stay valid as tasks are added
    add_row_inputs(n, "task", rows, t.J, t.drift);
    if (bounds) {
      const double inf = std::numeric_limits<double>::infinity();
      t.lower = &add_input<VectorXd>(n + "_lower", "lower bound of J qdd + drift of task " + n + " (default -inf)");
      t.upper = &add_input<VectorXd>(n + "_upper", "upper bound of J qdd + drift of task " + n + " (default +inf)");
      t.lower->set_shape({rows, 1});
      t.upper->set_shape({rows, 1});
      t.lower->set_default(VectorXd(VectorXd::Constant(rows, -inf)));
      t.upper->set_default(VectorXd(VectorXd::Constant(rows, inf)));
    } else {
      t.ddx_ref = &add_input<VectorXd>(n + "_ddx_ref", "desired acceleration of task " + n + " (default 0)");
      t.ddx_ref->set_shape({rows, 1});
      t.ddx_ref->set_default(VectorXd(VectorXd::Zero(rows)));
    }
    if (!constrained_) {  // the constrained mode has no damped level (docs/hqp.md sec. 6)
      add_parameter(n + "_damping", t.damping, "damping lambda of task " + n + " (0: none; units of the singular values of G T Z, T the "
                    "metric's change of variables: G's own with moore_penrose, Phi^(1/2)-scaled with support_consistent)",
                    [](const double& l) {
                      if (!(l >= 0 && std::isfinite(l))) throw Error("damping must be finite and >= 0", "SotTorqueSolver damping");
                    });
      add_parameter(n + "_damping_max", t.damping_max,
                    "variable damping of task " + n + ": lambda at a singularity (with " + n + "_damping_threshold)",
                    [](const double& l) {
                      if (!(l >= 0 && std::isfinite(l))) throw Error("damping_max must be finite and >= 0", "SotTorqueSolver damping_max");
                    });
      add_parameter(n + "_damping_threshold", t.damping_threshold,
                    "variable damping of task " + n + " starts when its smallest singular value is below this (0: off)",
                    [](const double& e) {
                      if (!(e >= 0 && std::isfinite(e)))
                        throw Error("damping_threshold must be finite and >= 0", "SotTorqueSolver damping_threshold");
                    });
    }
    add_parameter(n + "_active", t.active,
                  "task " + n + " is solved (true) or dropped (false: no freedom used, no torque added)");
    const std::size_t i = tasks_.size() - 1;
    auto& ddx = add_output<VectorXd>(n + "_ddx", "achieved acceleration of task " + n, [this, i](VectorXd& out, Tick tk) {
      solve_(tk);
      if (cmath_) out = cmath_->task_acceleration(static_cast<int>(i));
      else out = math_->task_acceleration(static_cast<int>(i));
    });
    auto& residual = add_output<double>(n + "_residual", bounds ? "distance of ddx to [lower, upper] of task " + n
                                                                 : "|ddx_ref - ddx| of task " + n,
                                        [this, i](double& out, Tick tk) {
      solve_(tk);
      if (cmath_) out = cmath_->residual_norm(static_cast<int>(i));
      else out = math_->residual_norm(static_cast<int>(i));
    });
    ddx.set_shape({rows, 1});
    (void)residual;
    configure();
  }

  // The outputs' sizes for this robot and support, whichever stage solves (both modes).
  void declare_output_shapes() {
    M_.set_shape({nv_, nv_});
    b_.set_shape({nv_, 1});
    tau_.set_shape({na(), 1});
    last_tau_.setZero(na());
    blend_from_.setZero(na());
    blend_seconds_ = 0.0;
    qdd_.set_shape({nv_, 1});
    f_.set_shape({contact_rows_, 1});
    touch_parameters();
  }

  // Builds the math layer for the current sizes (configuration: may allocate and throw).
  void configure() {
    if (nv_ < 1 || na() < 1) {
      math_.reset();
      cmath_.reset();
      return;
    }
    if (constrained_) {
      configure_constrained();
      return;
    }
    HierarchySettings hs;
    hs.metric = metric_ == "support_consistent" ? Metric::support_consistent : Metric::moore_penrose;
    hs.rank_threshold = rank_threshold_;
    std::vector<int> sizes;
    for (const auto& t : tasks_) sizes.push_back(static_cast<int>(t.rows));
    try {
      math_ = std::make_unique<WholeBodyInverseDynamics>(static_cast<int>(nv_), static_cast<int>(na()),
                                                         static_cast<int>(contact_rows_), sizes, hs);
    } catch (const std::invalid_argument& e) {
      throw Error(e.what(), name());
    }
    Js_.setZero(contact_rows_, nv_);
    as_.setZero(contact_rows_);
    declare_output_shapes();
  }

  // A size that does not fit is a wiring error (a source whose size is not known when
  // plugged): say which signal, what it should be and what it is.
  template <class T>
  const T& checked(Input<T>& in, Tick t, Eigen::Index rows, Eigen::Index cols) {
    const T& value = in(t);
    if (value.rows() != rows || value.cols() != cols)
      throw Error(in.path() + " is " + size_text(value.rows(), value.cols()) + ", expected " + size_text(rows, cols),
                  in.path() + " at tick " + std::to_string(t), "plug a signal of the expected size");
    return value;
  }

  void solve(Tick t) {
    if (constrained_) {
      solve_constrained(t);
      return;
    }
    if (!math_) require_nv("solve");
    const MatrixXd& M = checked(M_, t, nv_, nv_);
    const VectorXd& b = checked(b_, t, nv_, 1);
    for (const auto& c : contacts_) {
      const MatrixXd& J = checked(*c.J, t, c.rows, nv_);
      const VectorXd& drift = checked(*c.drift, t, c.rows, 1);
      if (c.active) {
        Js_.middleRows(c.offset, c.rows) = J;
        as_.segment(c.offset, c.rows) = drift;
      } else {  // released: zero rows, which the pseudo-inverse of J_S A^-1 J_S^T ignores
        Js_.middleRows(c.offset, c.rows).setZero();
        as_.segment(c.offset, c.rows).setZero();
      }
    }
    for (std::size_t i = 0; i < tasks_.size(); ++i) {
      const Task& task = tasks_[i];
      AccelerationTask& m = math_->task(static_cast<int>(i));
      m.J = checked(*task.J, t, task.rows, nv_);
      m.drift = checked(*task.drift, t, task.rows, 1);
      m.ddx_ref = checked(*task.ddx_ref, t, task.rows, 1);
      if (!task.active) {  // G = 0 exactly: rank 0 at any threshold, the level changes nothing
        m.J.setZero();
        m.drift.setZero();
      }
      math_->set_damping(static_cast<int>(i), task.damping);
      math_->set_variable_damping(static_cast<int>(i), task.damping_max, task.damping_threshold);
    }
    fault_value_ = !math_->solve(M, b, Js_, as_);
    if (fault_value_) [[unlikely]] diagnose(t);
    else bad_input_ = nullptr;
  }

  // After a failed solve: the first input with a non-finite value, if any (the values are
  // cached at t: no recomputation). Allocates nothing; diagnosis() words it.
  void diagnose(Tick t) {
    bad_input_ = nullptr;
    auto check = [&](auto& in) {
      if (!bad_input_ && !in(t).allFinite()) bad_input_ = &in;
    };
    check(M_);
    check(b_);
    for (const auto& c : contacts_)
      if (c.active) {
        check(*c.J);
        check(*c.drift);
        if (c.placement) check(*c.placement);
        if (c.max_force && !bad_input_ && std::isnan((*c.max_force)(t)(0))) bad_input_ = c.max_force;
      }
    for (auto* bound : {torque_lower_, torque_upper_})  // may be infinite, not NaN
      if (bound && !bad_input_ && (*bound)(t).hasNaN()) bad_input_ = bound;
    for (const auto& task : tasks_)
      if (task.active) {
        check(*task.J);
        check(*task.drift);
        if (task.ddx_ref) check(*task.ddx_ref);
        for (auto* bound : {task.lower, task.upper})  // bounds may be infinite, not NaN
          if (bound && !bad_input_ && (*bound)(t).hasNaN()) bad_input_ = bound;
      }
  }

  std::string diagnosis() const {
    if (constrained_) return constrained_diagnosis();
    if (!math_ || !fault_value_) return "ok";
    if (bad_input_) return "the last solve failed: " + bad_input_->path() + " has a non-finite value";
    if (math_->failure() == WholeBodyInverseDynamics::Failure::contact_dynamics)
      return "the last solve failed in the contact-consistent dynamics: M is not positive definite, or the "
             "supports' Jacobians make them non-finite; check M and the <contact>_J inputs";
    return "the last solve failed in the task hierarchy (its metric is not positive definite, or a result is not "
           "finite); check the tasks' Jacobians and references, and the metric";
  }

  // --- the constrained mode (docs/hqp.md sec. 6) ---

  // Its parameters, command and outputs, made once when `constrained` is first set.
  void add_constrained_interface() {
    if (constrained_interface_) return;
    constrained_interface_ = true;
    auto positive = [](const char* what) {
      return [what](const double& v) {
        if (!(v > 0 && std::isfinite(v))) throw Error(std::string(what) + " must be finite and > 0", "SotTorqueSolver");
      };
    };
    add_parameter("friction", geometry_.friction,
                  "mu of the friction pyramid |f_x|, |f_y| <= mu f_z at each sole corner (inside a circular cone of "
                  "mu_c when mu <= mu_c / sqrt 2)", positive("friction"));
    add_parameter("sole_length", geometry_.length, "length of every sole's rectangle along its x [m]", positive("sole_length"));
    add_parameter("sole_width", geometry_.width, "width of every sole's rectangle along its y [m]", positive("sole_width"));
    add_parameter("sole_center_x", geometry_.center_x, "the rectangle's centre in the sole frame, x [m]",
                  [](const double& v) { if (!std::isfinite(v)) throw Error("sole_center_x must be finite", "SotTorqueSolver"); });
    add_parameter("sole_center_y", geometry_.center_y, "the rectangle's centre in the sole frame, y [m]",
                  [](const double& v) { if (!std::isfinite(v)) throw Error("sole_center_y must be finite", "SotTorqueSolver"); });
    add_parameter("min_normal_force", geometry_.min_normal_force, "f_z >= this on every active sole [N] (0: unilateral)",
                  [](const double& v) {
                    if (!(v >= 0 && std::isfinite(v))) throw Error("min_normal_force must be finite and >= 0", "SotTorqueSolver");
                  });
    add_parameter("torque_limit", torque_limit_,
                  "|tau_j| <= torque_limit[j] (na values > 0, inf: none; {} for no limit at all)",
                  [this](const VectorXd& v) {
                    if (v.size() != 0 && v.size() != na())
                      throw Error("torque_limit has " + std::to_string(v.size()) + " values, expected na = " +
                                  std::to_string(na()) + " (or none)", "SotTorqueSolver.torque_limit",
                                  "give one limit per actuated joint, in the order of tau");
                    for (Eigen::Index j = 0; j < v.size(); ++j)
                      if (!(v(j) > 0))
                        throw Error("torque_limit[" + std::to_string(j + 1) + "] must be > 0 (inf: no limit)",
                                    "SotTorqueSolver.torque_limit");
                  });
    add_parameter("cop_region", cop_region_,
                  "where each sole's centre of pressure is kept: \"rectangle\" (the sole) or \"diamond\" "
                  "(|p_x|/X + |p_y|/Y <= 1: every corner of a rigid foot on 4 equal springs stays down)",
                  one_of("SotTorqueSolver.cop_region", {"rectangle", "diamond"}),
                  [this] { geometry_.cop_region = cop_region_ == "diamond" ? CopRegion::diamond : CopRegion::rectangle; });
    add_parameter("min_corner_force", geometry_.min_corner_force,
                  "with cop_region = \"diamond\": each corner force of the 4-spring foot >= this [N] (0: the diamond "
                  "itself; a sole keeps at least 4 times it)",
                  [](const double& v) {
                    if (!(v >= 0 && std::isfinite(v))) throw Error("min_corner_force must be finite and >= 0", "SotTorqueSolver");
                  });
    add_parameter("moment_weight", moment_weight_,
                  "with regularisation = \"torque_and_moments\": the weight of each sole's moments at its centre "
                  "against the torques in the last level (>= 0)",
                  [](const double& v) {
                    if (!(v >= 0 && std::isfinite(v))) throw Error("moment_weight must be finite and >= 0", "SotTorqueSolver");
                  });
    add_parameter("regularisation", regularisation_,
                  "the last level: \"torque\" (tau = 0: the internal forces of today's solver), \"wrench\" (w = 0) "
                  "or \"torque_and_moments\" (tau = 0 and moment_weight times each sole's moments at its centre = 0)",
                  [this, is_word = one_of("SotTorqueSolver.regularisation", {"torque", "wrench", "torque_and_moments"})](
                      const std::string& r) {
                    is_word(r);
                    if (!tasks_.empty()) throw Error("regularisation cannot change once tasks exist", "SotTorqueSolver.regularisation");
                  },
                  [this] { configure(); });
    torque_lower_ = &add_input<VectorXd>("torque_lower", "time-varying lower torque bounds (na values [N m], -inf: none; "
                                                         "default empty: none), intersected with -torque_limit");
    torque_upper_ = &add_input<VectorXd>("torque_upper", "time-varying upper torque bounds (na values [N m], +inf: none; "
                                                         "default empty: none), intersected with torque_limit");
    for (Input<VectorXd>* in : {torque_lower_, torque_upper_}) in->set_default(VectorXd());
    torque_rate_ = VectorXd::Constant(1, kDefaultTorqueRate);
    add_parameter("torque_rate", torque_rate_,
                  "the torque-rate level: |tau_j - tau_j(last solve)| <= torque_rate[j] x the time since it [N m/s] "
                  "(one value: every joint; na values; {} or inf: off, the exact lexicographic optimum). Below the "
                  "cones (they never yield to it), above every task (no task makes the torque step)",
                  [this](const VectorXd& v) {
                    if (v.size() != 0 && v.size() != 1 && v.size() != na())
                      throw Error("torque_rate has " + std::to_string(v.size()) + " values, expected 1 or na = " +
                                      std::to_string(na()) + " (or none)",
                                  "SotTorqueSolver.torque_rate", "give one rate for every joint, or one per actuated joint");
                    for (Eigen::Index j = 0; j < v.size(); ++j)
                      if (!(v(j) > 0))
                        throw Error("torque_rate[" + std::to_string(j + 1) + "] must be > 0 [N m/s] (inf: no bound)",
                                    "SotTorqueSolver.torque_rate", "set torque_rate = {} to switch the level off");
                  });
    add_parameter("torque_rate_trigger", torque_rate_trigger_,
                  "when the torque-rate level binds: \"on_change\" (from a solve whose exact optimum's active set changed or a sole was "
                  "released, until the exact optimum is one step away; elsewhere the exact optimum) or "
                  "\"always\" (every solve: fast references are rate-limited too)",
                  one_of("SotTorqueSolver.torque_rate_trigger", {"on_change", "always"}));
    add_parameter("torque_bounds_yield", torque_bounds_yield_,
                  "where torque_lower/upper and the cones cannot both hold (or the search hits its cap), solve "
                  "again with torque_limit alone: the cones win (false: the least-violating torque of both)");
    add_output_of(solve_, "torque_bounds_dropped",
                  "the last solve dropped torque_lower/upper (torque_bounds_yield: they and the cones could not both "
                  "hold)",
                  bounds_dropped_);
    auto& status = add_output<std::int64_t>("status", "constrained mode: 0 optimal, 1 infeasible (the bounds cannot "
                                                      "all hold: least-violating torque), 2 iteration cap, 3 invalid "
                                                      "input, 4 numerical failure (3, 4: fault, last good outputs held)",
                                            [this](std::int64_t& out, Tick t) {
                                              solve_(t);
                                              out = cmath_ ? static_cast<std::int64_t>(cmath_->status()) : 0;
                                            });
    auto& active = add_output<std::int64_t>("active_constraints",
                                            "constrained mode: inequality rows at a bound (cones, torque limits, "
                                            "bounded tasks); diagnosis() names them",
                                            [this](std::int64_t& out, Tick t) {
                                              solve_(t);
                                              out = cmath_ ? cmath_->workspace().active_inequalities(cmath_->problem()) : 0;
                                            });
    auto& binding = add_output<std::int64_t>("torque_rate_binding",
                                             "constrained mode: joints whose torque is at the torque_rate bound in the "
                                             "last solve (the tasks took what was left)",
                                             [this](std::int64_t& out, Tick t) {
                                               solve_(t);
                                               out = 0;
                                               if (cmath_)
                                                 for (int j = 0; j < cmath_->na(); ++j) out += cmath_->torque_rate_binding(j) != 0;
                                             });
    add_output_of(solve_, "active_set_changes",
                  "constrained mode: the solves so far whose active set differed from the one before (where the "
                  "exact optimum can jump)",
                  active_set_changes_);
    (void)status;
    (void)active;
    auto& engaged = add_output<bool>("torque_rate_engaged",
                                     "constrained mode: the last solve was the rate-bounded one (torque_rate_trigger "
                                     "on_change: from an active-set change or a release until the exact optimum is one "
                                     "step away)",
                                     [this](bool& out, Tick t) {
                                       solve_(t);
                                       out = cmath_ && cmath_->rate_engaged();
                                     });
    (void)binding;
    (void)engaged;
  }

  // The torque-rate level's per-solve step: torque_rate x the time since the last solve.
  void set_torque_step(Tick t) {
    VectorXd& step = cmath_->torque_step();
    const double elapsed = last_solve_tick_ < 0 ? 0.0 : static_cast<double>(t - last_solve_tick_) * graph().dt();
    last_solve_tick_ = t;
    if (torque_rate_.size() == 0 || elapsed <= 0.0) {
      step.setConstant(std::numeric_limits<double>::infinity());
      return;
    }
    if (torque_rate_.size() == 1) {
      step.setConstant(torque_rate_(0) * elapsed);
    } else if (torque_rate_.size() == step.size()) {
      step = torque_rate_ * elapsed;  // sized alike: no allocation
    } else {
      throw Error("torque_rate has " + std::to_string(torque_rate_.size()) + " values, expected 1 or na = " +
                      std::to_string(step.size()),
                  name() + ".torque_rate at tick " + std::to_string(t), "set it again after changing nv");
    }
  }

  void configure_constrained() {
    math_.reset();
    std::vector<int> sizes;
    for (const auto& t : tasks_) sizes.push_back(static_cast<int>(t.rows));
    try {
      cmath_ = std::make_unique<ConstrainedInverseDynamics>(
          static_cast<int>(nv_), static_cast<int>(na()), static_cast<int>(contacts_.size()), sizes,
          regularisation_ == "wrench"               ? Regularisation::wrench
          : regularisation_ == "torque_and_moments" ? Regularisation::torque_and_moments
                                                    : Regularisation::torque);
    } catch (const std::invalid_argument& e) {
      throw Error(e.what(), name());
    }
    last_solve_tick_ = -1;
    for (std::size_t i = 0; i < tasks_.size(); ++i)
      if (!tasks_[i].lower) cmath_->task(static_cast<int>(i)).set_reference(VectorXd::Zero(tasks_[i].rows));
    declare_output_shapes();
  }

  void solve_constrained(Tick t) {
    if (!cmath_) require_nv("solve");
    const MatrixXd& M = checked(M_, t, nv_, nv_);
    const VectorXd& b = checked(b_, t, nv_, 1);
    for (std::size_t k = 0; k < contacts_.size(); ++k) {
      const Contact& c = contacts_[k];
      ConstrainedSole& sole = cmath_->sole(static_cast<int>(k));
      sole.J = checked(*c.J, t, 6, nv_);
      sole.drift = checked(*c.drift, t, 6, 1);
      sole.R = checked(*c.placement, t, 4, 4).topLeftCorner<3, 3>();
      sole.geometry = geometry_;
      // below 0: 0 (a ramp past its end holds the sole at 0); NaN stays NaN, an invalid input
      // (fault, the last good outputs held)
      const double f_max = checked(*c.max_force, t, 1, 1)(0);
      sole.geometry.max_normal_force = f_max < 0 ? 0.0 : f_max;
      sole.active = c.active;
    }
    for (std::size_t i = 0; i < tasks_.size(); ++i) {
      const Task& task = tasks_[i];
      BoundedTask& m = cmath_->task(static_cast<int>(i));
      m.J = checked(*task.J, t, task.rows, nv_);
      m.drift = checked(*task.drift, t, task.rows, 1);
      if (task.lower) {
        m.lower = checked(*task.lower, t, task.rows, 1);
        m.upper = checked(*task.upper, t, task.rows, 1);
      } else {
        m.set_reference(checked(*task.ddx_ref, t, task.rows, 1));
      }
      m.active = task.active;
    }
    cmath_->moment_weight() = moment_weight_;
    cmath_->rate_trigger() = torque_rate_trigger_ == "always" ? RateTrigger::always : RateTrigger::on_change;
    set_torque_step(t);
    const bool rate_bounded = set_torque_bounds(t);
    fault_value_ = !cmath_->solve(M, b);
    // The time-varying bounds share the cones' hard level: where the two cannot both hold
    // (or the search hits its cap) the least-violating torque would violate the cones too.
    // With `torque_bounds_yield`, the cones win: the solve is made again with torque_limit
    // alone (the active set warm from the first), and torque_bounds_dropped says so.
    bounds_dropped_ = false;
    if (rate_bounded && torque_bounds_yield_ && !fault_value_ && cmath_->status() != HqpStatus::optimal) {
      set_limit_bounds();
      fault_value_ = !cmath_->solve(M, b);
      bounds_dropped_ = true;
    }
    if (!fault_value_ && cmath_->active_set_changed()) ++active_set_changes_;
    if (fault_value_) [[unlikely]] diagnose(t);
    else bad_input_ = nullptr;
  }

  // |tau| <= torque_limit intersected with [torque_lower, torque_upper]. Where the two do
  // not overlap (a joint that can only reach torques beyond its limit within the horizon),
  // the bound is the reachable torque nearest to the limit: what the actuator can do.
  // NaN bounds stay NaN: an invalid input (fault, the last good outputs held).
  // Returns whether a time-varying bound was given.
  bool set_torque_bounds(Tick t) {
    set_limit_bounds();
    VectorXd& lo = cmath_->torque_lower();
    VectorXd& hi = cmath_->torque_upper();
    constexpr double inf = std::numeric_limits<double>::infinity();
    const VectorXd& reach_lo = rate_bound(*torque_lower_, t);
    const VectorXd& reach_hi = rate_bound(*torque_upper_, t);
    const bool has_lo = reach_lo.size() != 0, has_hi = reach_hi.size() != 0;
    for (Eigen::Index j = 0; j < na(); ++j) {
      const double l = has_lo ? reach_lo[j] : -inf, u = has_hi ? reach_hi[j] : inf;
      if (std::isnan(l) || std::isnan(u)) {
        lo[j] = std::isnan(l) ? l : lo[j];
        hi[j] = std::isnan(u) ? u : hi[j];
      } else if (u < lo[j]) {
        lo[j] = hi[j] = u;
      } else if (l > hi[j]) {
        lo[j] = hi[j] = l;
      } else {
        lo[j] = std::max(lo[j], l);
        hi[j] = std::min(hi[j], u);
      }
    }
    return has_lo || has_hi;
  }
  // |tau| <= torque_limit alone (none: unbounded).
  void set_limit_bounds() {
    constexpr double inf = std::numeric_limits<double>::infinity();
    VectorXd& lo = cmath_->torque_lower();
    VectorXd& hi = cmath_->torque_upper();
    if (torque_limit_.size() == na()) {
      hi = torque_limit_;
      lo = -torque_limit_;
    } else {
      hi.setConstant(inf);
      lo.setConstant(-inf);
    }
  }
  // torque_lower or torque_upper at t: empty (none) or na values, else a wiring error.
  const VectorXd& rate_bound(Input<VectorXd>& in, Tick t) {
    const VectorXd& v = in(t);
    if (v.size() != 0 && v.size() != na())
      throw Error(in.path() + " has " + std::to_string(v.size()) + " values, expected na = " + std::to_string(na()) +
                      " (or none)",
                  in.path() + " at tick " + std::to_string(t),
                  "plug one bound per actuated joint in the order of tau (e.g. VsaActuatorArray.torque_lower), or "
                  "set it to {} for none");
    return v;
  }

  bool is_force_bound(const InputBase* in) const {
    for (const auto& c : contacts_)
      if (in == c.max_force) return true;
    return false;
  }

  std::string constrained_diagnosis() const {
    if (!cmath_) return "ok";
    const ConstrainedInverseDynamics& c = *cmath_;
    std::string out;
    if (fault_value_) {
      out = bad_input_ ? "the last solve failed: " + bad_input_->path() + " has a " +
                             (is_force_bound(bad_input_) || bad_input_ == torque_lower_ || bad_input_ == torque_upper_ ? "NaN" : "non-finite") + " value"
                       : std::string("the last solve failed: ") + to_string(c.status()) +
                             " (crossed bounds lower > upper in a task, or a non-finite result); check the bounds";
      return out + "; outputs hold the last good solve";
    }
    out = to_string(c.status());
    if (bounds_dropped_) out += " (solved again without torque_lower/upper: with them the cones could not hold)";
    switch (c.failed_level_kind()) {
      case ConstrainedInverseDynamics::LevelKind::none: break;
      case ConstrainedInverseDynamics::LevelKind::dynamics:
        out += "; failing level: the dynamics and the rigid soles (check the soles' Jacobians)";
        break;
      case ConstrainedInverseDynamics::LevelKind::bounds:
        out += "; failing level: the wrench cones and torque limits cannot all hold (the torque is the least-violating "
               "one: raise torque_limit or friction, or ask less of the tasks; with torque_lower/upper plugged, "
               "the actuators cannot reach a torque the cones allow within their horizon)";
        break;
      case ConstrainedInverseDynamics::LevelKind::torque_rate:
        out += "; failing level: the torque rate";
        break;
      case ConstrainedInverseDynamics::LevelKind::task:
        out += "; failing level: task '" + tasks_[static_cast<std::size_t>(c.failed_task())].name + "'";
        break;
      case ConstrainedInverseDynamics::LevelKind::regularisation: out += "; failing level: the regularisation"; break;
    }
    std::string active;
    auto add = [&](const std::string& a) { active += (active.empty() ? "" : ", ") + a; };
    for (std::size_t k = 0; k < contacts_.size(); ++k)
      for (int r = 0; r < kWrenchConeRows; ++r)
        if (contacts_[k].active && c.cone_active(static_cast<int>(k), r))
          add(contacts_[k].name + "." + wrench_cone_row_name(r, geometry_.cop_region) +
              (r >= 9 ? std::to_string((r - 9) % 4 + 1) : ""));
    for (int j = 0; j < c.na(); ++j)
      if (const int side = c.torque_at_limit(j); side != 0)
        add("tau[" + std::to_string(j + 1) + "]" + (side > 0 ? " at +limit" : " at -limit"));
    for (int j = 0; j < c.na(); ++j)
      if (const int side = c.torque_rate_binding(j); side != 0)
        add("tau[" + std::to_string(j + 1) + "]" + (side > 0 ? " at +torque_rate" : " at -torque_rate"));
    if (c.torque_rate_violation() > 0)
      out += "; the cones forced a torque step beyond torque_rate (" + std::to_string(c.torque_rate_violation()) +
             " N m over the joints)";
    for (std::size_t i = 0; i < tasks_.size(); ++i)
      if (tasks_[i].lower)
        for (Eigen::Index r = 0; r < tasks_[i].rows; ++r)
          if (const int side = c.task_bound_active(static_cast<int>(i), static_cast<int>(r)); side != 0)
            add(tasks_[i].name + "[" + std::to_string(r + 1) + "]" + (side > 0 ? " at upper" : " at lower"));
    return out + "; active constraints: " + (active.empty() ? "none" : active);
  }

  std::int64_t nv_ = 0;
  bool free_flyer_ = true;
  bool constrained_ = false, constrained_interface_ = false;
  SoleGeometry geometry_;
  VectorXd torque_limit_;
  Input<VectorXd>* torque_lower_ = nullptr;  // constrained mode: time-varying torque bounds
  Input<VectorXd>* torque_upper_ = nullptr;
  bool torque_bounds_yield_ = false, bounds_dropped_ = false;
  std::string torque_rate_trigger_ = "on_change";
  VectorXd torque_rate_;  // the torque-rate level [N m/s] (add_constrained_interface sets its default)
  Tick last_solve_tick_ = -1;
  std::int64_t active_set_changes_ = 0;
  std::string regularisation_ = "torque";
  std::string cop_region_ = "rectangle";
  double moment_weight_ = 0.1;
  std::unique_ptr<ConstrainedInverseDynamics> cmath_;
  std::string metric_ = "moore_penrose";
  double rank_threshold_ = HierarchySettings{}.rank_threshold;
  std::deque<Contact> contacts_;
  std::deque<Task> tasks_;
  Eigen::Index contact_rows_ = 0;
  std::unique_ptr<WholeBodyInverseDynamics> math_;
  MatrixXd Js_;
  VectorXd as_;
  bool fault_value_ = false;
  const InputBase* bad_input_ = nullptr;  // after a failed solve: the first non-finite input
  // blend(): the torque output from blend_from_ (the output when it was called) to the
  // solves' over blend_seconds_ from the first solve after it (blend_start_)
  VectorXd last_tau_, blend_from_;
  double blend_seconds_ = 0.0;
  Tick blend_start_ = -1;

  Input<MatrixXd>& M_ = add_input<MatrixXd>("M", "joint-space inertia matrix (nv x nv, RobotDynamics.M)");
  Input<VectorXd>& b_ = add_input<VectorXd>("b", "nonlinear effects C(q, v) v + g(q) (nv, RobotDynamics.b)");
  // The one solve of a tick (its value: how many solves ran); every output reads it.
  Output<std::int64_t>& solve_ =
      add_shared_computation("solve", "runs the solve (count of solves)", [this](Tick t) { solve(t); });
  Output<VectorXd>& tau_ = add_output<VectorXd>("tau", "joint torques (na; during a blend(), the blend)",
                                                [this](VectorXd& out, Tick t) {
    solve_(t);
    if (cmath_) out = cmath_->tau();
    else out = math_->tau();
    if (blend_seconds_ > 0) {  // from blend_from_ to the solve's, s = 3 u^2 - 2 u^3
      if (blend_start_ < 0) blend_start_ = t;
      const double u = static_cast<double>(t - blend_start_) * graph().dt() / blend_seconds_;
      if (u >= 1.0) {
        blend_seconds_ = 0.0;
      } else {
        const double s = u * u * (3.0 - 2.0 * u);
        out = blend_from_ + s * (out - blend_from_);  // sized alike: no allocation
      }
    }
    last_tau_ = out;
  });
  Output<VectorXd>& qdd_ = add_output<VectorXd>("qdd", "predicted acceleration (nv)", [this](VectorXd& out, Tick t) {
    solve_(t);
    if (cmath_) out = cmath_->qdd();
    else out = math_->qdd();
  });
  Output<VectorXd>& f_ = add_output<VectorXd>("f", "predicted contact forces on the robot, stacked (world axes)",
                                              [this](VectorXd& out, Tick t) {
                                                solve_(t);
                                                if (cmath_) out = cmath_->wrench();
                                                else out = math_->contact_force();
                                              });
  Output<bool>& fault_ = add_output_of(solve_, "fault",
                                       "the last solve failed (outputs hold the last good values, zeros before the "
                                       "first; diagnosis() says why)",
                                       fault_value_);
};

}  // namespace

void register_torque_solver(EntityFactory& factory) {
  factory.add<SotTorqueSolver>("SotTorqueSolver", "whole-body torques from a strict hierarchy of acceleration tasks");
}

}  // namespace sotvsa::sot
