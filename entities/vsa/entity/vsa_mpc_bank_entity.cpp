// VsaMpcBank: the joint stage of a whole robot, one entity for the MPCs of all its VSA
// joints, wrapping vsa::VsaMpcBank (joints solved four at a time in SIMD lockstep; each
// joint's output is what its own VsaMpc would give). It replaces N VsaMpc entities and
// their Selections: the signals are stacked, in the robot's joint order, the layout of
// VsaActuatorArray's stacked signals:
//
//   tau_ref (N) -------------------------> bank.tau_ref
//   array.x (4N), robot.joint_v (N), array.ddq (N) --> bank.x, dq, ddq
//   bank.motor_accel (2N) ----------------> array.motor_accel
//
// Inputs: x (x1, x2, x1', x2' per joint), tau_ref, K_ref (default NaN: free stiffness;
// a finite element tracks that joint's stiffness, switched per joint as VsaMpc does),
// dq, ddq (feed-forward, `feedforward`), tau_ref_rate (0 by default), tau (measured
// torques for the torque-offset observer, `observer_rate`; NaN by default). Outputs: stacked
// motor_accel (theta1'', x2'' per joint), tau_pred, K_pred, iterations, cost, faults
// (1 where the joint's MPC holds a safe command), fault (any), solve_us (wall time of the
// whole bank's tick, its lane groups shared with the run's helpers if it has some:
// RunOptions::helpers); per joint i (0-based), created with the joints, iterations_<i> and
// fault_<i>, for a per-joint TorqueMetrics.
//
// As VsaMpc: one solve per tick, forward in time only, run by motor_accel; every other
// output reads that solve. Sizes are declared when `models` is first set, so a plug of
// the wrong size is refused; a wrong size arriving anyway (from a source of unfixed
// size) makes every joint's input non-finite for that tick: the MPCs fault and hold safe
// commands, nothing throws and nothing allocates.
#include "vsa_entities.hpp"

#include "actuator_choice.hpp"
#include "mpc_tuning_entity.hpp"
#include "stiffness_reference.hpp"

#include "vsa/math/vsa_mpc_bank.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

namespace sotvsa::vsa {
namespace {

using Eigen::VectorXd;

class VsaMpcBankEntity final : public MpcTuningEntity {
public:
  VsaMpcBankEntity(Graph& g, std::string name)
      : MpcTuningEntity(g, std::move(name), "VsaMpcBank",
               "the MPCs of a robot's VSA joints (VsaMpc each), solved four at a time in lockstep; stacked signals") {
    add_parameter("models", models_,
                  "one actuator per joint, space separated (\"AwAS\", \"MACCEPA\", \"SEA\"), in the robot's joint "
                  "order; the first setting fixes the size and creates the per-joint signals",
                  {}, [this] { rebuild(); });
    add_typed_command("diagnosis", "which joints' last solve faulted and why (\"ok\" if none did)", [this] {
      std::string all = size_fault();
      for (int j = 0; bank_ && all.empty() && j < size(); ++j)
        if (const std::string why = describe_fault(bank_->output(j)); !why.empty())
          all += (all.empty() ? "" : "; ") + ("joint " + std::to_string(j) + ": " + why);
      return all.empty() ? std::string("ok") : all;
    });
    add_typed_command("reset", "forget every joint's warm start", [this] {
      bank().reset();
      last_solved_ = kNever;
      touch_parameters();
    });
    add_typed_command("model_parameter", "set a parameter of joint i's predicted actuator (e.g. \"k\")",
                {{"joint", "joint index (0-based)"}, {"name", "parameter name"}, {"value", "value"}},
                [this](std::int64_t i, const std::string& parameter, double value) {
                  if (i < 0 || i >= size())
                    throw Error("no joint " + std::to_string(i), this->name() + ".model_parameter",
                                "give an index in [0, " + std::to_string(size() - 1) + "]");
                  set_model_parameter(*models_owned_[static_cast<std::size_t>(i)], this->name(), parameter, value);
                  configure();
                });
    add_typed_command("layout", "how the joints are solved: lane groups, scalar joints, instruction set", [this] {
      const VsaMpcBank& b = bank();
      return std::to_string(b.size()) + " joints: " + std::to_string(b.lane_groups()) + " lane groups (" +
             b.instruction_set() + "), " + std::to_string(b.scalar_joints()) + " scalar";
    });
    solve_us_.set_shape({1, 1});
  }

private:
  int size() const { return static_cast<int>(models_owned_.size()); }
  VsaMpcBank& bank() const {
    if (!bank_) throw Error("no joints yet", name(), "set " + name() + ".models = \"AwAS MACCEPA ...\" first");
    return *bank_;
  }

  // Parse `models` and build the bank for them before replacing anything: a refused
  // setting keeps the old models and bank whole. A later setting must keep N: signals
  // cannot be removed while something may be plugged into them.
  void rebuild() {
    std::vector<std::unique_ptr<ActuatorModel>> models = make_actuator_models(models_, name(), "VsaMpcBank", bank_ ? size() : 0);
    const int n = static_cast<int>(models.size());
    Configured c = build_bank(models);
    const bool first = !bank_;
    install(std::move(c));  // the new bank points into `models`, whose objects stay put
    models_owned_ = std::move(models);
    if (first) create_joint_signals(n);
  }
  void configure() override {
    if (bank_) install(build_bank(models_owned_));
  }

  struct Configured {
    std::unique_ptr<VsaMpcBank> bank;
    std::vector<double> w_K;  // per joint, the stiffness weight where K_ref is finite
  };
  Configured build_bank(const std::vector<std::unique_ptr<ActuatorModel>>& models) const {
    const std::size_t n = models.size();
    std::vector<const ActuatorModel*> pointers(n);
    std::vector<VsaMpcSettings> settings(n);
    Configured c;
    c.w_K.assign(n, 0.0);
    for (std::size_t j = 0; j < n; ++j) {
      const ActuatorModel& m = *models[j];
      pointers[j] = &m;
      settings[j] = settings_for(m);  // free stiffness until a finite K_ref arrives
      c.w_K[j] = stiffness_weight_for(m);
    }
    try {
      c.bank = std::make_unique<VsaMpcBank>(pointers, settings);
    } catch (const std::invalid_argument& e) {
      throw Error(e.what(), name(), "check the horizon, max_iterations and the models' parameters");
    }
    return c;
  }
  // The per-tick buffers are sized here, once per configuration.
  void install(Configured c) {
    bank_ = std::move(c.bank);
    w_K_ = std::move(c.w_K);
    dt_ = graph().dt();
    stiffness_mode_.assign(w_K_.size(), 0);
    inputs_.assign(w_K_.size(), VsaMpcInput{});
    last_solved_ = kNever;
    touch_parameters();
  }

  void create_joint_signals(int n) {
    size_mpc_inputs(mpc_inputs_, n);  // a value of another size faults every joint (solve())
    K_ref_.check_constants([this](const VectorXd& K) {
      std::vector<const ActuatorModel*> models;
      for (const auto& m : models_owned_) models.push_back(m.get());
      check_stiffness_references(K, models, K_ref_.path());
    });
    motor_accel_.set_shape({2 * n, 1});
    for (auto* o : {&tau_pred_, &K_pred_, &iterations_, &cost_, &faults_}) o->set_shape({n, 1});
    for (int i = 0; i < n; ++i) {
      const std::string s = std::to_string(i);
      add_output<VectorXd>("iterations_" + s, "joint " + s + ": DDP iterations this tick", [this, i](VectorXd& v, Tick t) {
        v.setConstant(1, result(t, i).stats.iterations);
      }).set_shape({1, 1});
      add_output<bool>("fault_" + s, "joint " + s + ": true while its MPC holds a safe command",
                       [this, i](bool& b, Tick t) { b = result(t, i).fault; });
    }
  }

  void prepare() override {
    if (bank_ && dt_ != graph().dt()) configure();
  }

  // One solve per tick, forward in time only (as VsaMpc): the warm starts and safe plans
  // are state, so a read at an earlier tick returns the last solution and a read ahead
  // of the graph's clock is refused (its measured state does not exist yet).
  void solve(Tick t) {
    if (t > graph().now())
      throw Error("the MPCs can solve only up to the current tick " + std::to_string(graph().now()) +
                      ", not at tick " + std::to_string(t),
                  name(), "run to that tick first");
    VsaMpcBank& bank = this->bank();
    if (t <= last_solved_) return;
    last_solved_ = t;
    const int n = size();
    // A wrong size: reported by every joint's MPC as a non-finite input.
    const bool sized = read_mpc_inputs(mpc_inputs_, t, inputs_);
    for (int j = 0; sized && j < n; ++j) {
      const VsaMpcInput& in = inputs_[static_cast<std::size_t>(j)];
      // Stiffness weights follow whether K_ref is given for the joint at this tick; the
      // switch keeps its warm start (VsaMpc::set_stiffness_weights).
      const bool with_stiffness = std::isfinite(in.stiffness_ref);
      if (with_stiffness != static_cast<bool>(stiffness_mode_[static_cast<std::size_t>(j)])) {
        const double w = with_stiffness ? w_K_[static_cast<std::size_t>(j)] : 0.0;
        bank.set_stiffness_weights(j, w, 10.0 * w);
        stiffness_mode_[static_cast<std::size_t>(j)] = with_stiffness;
      }
    }
    const auto start = std::chrono::steady_clock::now();
    // The lane groups are independent: the run's helper threads may take some (the same
    // values whoever solves which).
    struct Items {
      VsaMpcBank& bank;
      std::span<const VsaMpcInput> inputs;
      void operator()(int i) noexcept { bank.step_item(i, inputs); }
    } items{bank, inputs_};
    graph().work_share().run(bank.work_items(), items);
    solve_us_value_ = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  }
  // Runs this tick's solve once (through motor_accel's cache), for the other outputs.
  void solved(Tick t) { motor_accel_(t); }
  const VsaMpcOutput& result(Tick t, int j) {
    solved(t);
    return bank_->output(j);
  }
  template <class Fn>
  void per_joint(VectorXd& v, Tick t, Fn&& value_of) {
    solved(t);
    v.resize(size());
    for (int j = 0; j < size(); ++j) v[j] = value_of(bank_->output(j));
  }

  std::string models_;
  double dt_ = 0.0;
  Tick last_solved_ = kNever;
  double solve_us_value_ = 0.0;
  std::vector<std::unique_ptr<ActuatorModel>> models_owned_;  // the bank points into them
  std::unique_ptr<VsaMpcBank> bank_;
  std::vector<VsaMpcInput> inputs_;
  std::vector<double> w_K_;
  std::vector<std::uint8_t> stiffness_mode_;  // per joint: stiffness weights on

  Input<VectorXd>& x_ = add_input<VectorXd>("x", "measured spring states, (x1, x2, x1', x2') per joint (4N), e.g. "
                                            "VsaActuatorArray.x");
  Input<VectorXd>& tau_ref_ = add_input<VectorXd>("tau_ref", "torque references tau* (N) [N m]");
  Input<VectorXd>& K_ref_ = add_input<VectorXd>("K_ref", "stiffness references K* (N) [N m/rad]; NaN (default): that "
                                                "joint's stiffness is free");
  Input<VectorXd>& dq_ = add_input<VectorXd>("dq", "link velocities q' (N) [rad/s] (shift the motor-rate bounds); "
                                             "default 0");
  Input<VectorXd>& ddq_ = add_input<VectorXd>("ddq", "link-acceleration feed-forward q'' (N) [rad/s^2], e.g. "
                                              "VsaActuatorArray.ddq; default 0");
  Input<VectorXd>& tau_ref_rate_ = add_input<VectorXd>("tau_ref_rate", "d tau*/dt previewed over the horizon (N) "
                                                       "[N m/s]; default 0");
  Input<VectorXd>& K_ref_rate_ = add_input<VectorXd>("K_ref_rate", "d K*/dt previewed over the horizon (N) "
                                                     "[N m/rad/s], as tau_ref_rate; default 0");
  Input<VectorXd>& tau_ = add_input<VectorXd>("tau", "measured joint torques (N) [N m] for the torque-offset observer "
                                              "(observer_rate), e.g. VsaActuatorArray.tau; default NaN (none)");
  const MpcInputs mpc_inputs_{x_, tau_ref_, K_ref_, dq_, ddq_, tau_ref_rate_, K_ref_rate_, tau_};
  Output<VectorXd>& motor_accel_ = add_output<VectorXd>(
      "motor_accel", "motor acceleration commands, (theta1'', x2'') per joint (2N), for VsaActuatorArray.motor_accel",
      [this](VectorXd& v, Tick t) {
        solve(t);
        v.resize(2 * size());
        for (int j = 0; j < size(); ++j) v.segment<2>(2 * j) = bank_->output(j).motor_accel;
      });
  Output<VectorXd>& tau_pred_ = add_output<VectorXd>("tau_pred", "predicted torques at the next sample (N) [N m]",
                                                     [this](VectorXd& v, Tick t) {
                                                       per_joint(v, t, [](const VsaMpcOutput& o) { return o.predicted_torque; });
                                                     });
  Output<VectorXd>& K_pred_ = add_output<VectorXd>("K_pred", "predicted stiffnesses at the next sample (N) [N m/rad]",
                                                   [this](VectorXd& v, Tick t) {
                                                     per_joint(v, t, [](const VsaMpcOutput& o) { return o.predicted_stiffness; });
                                                   });
  Output<VectorXd>& iterations_ = add_output<VectorXd>("iterations", "DDP iterations this tick (N)", [this](VectorXd& v, Tick t) {
    per_joint(v, t, [](const VsaMpcOutput& o) { return static_cast<double>(o.stats.iterations); });
  });
  Output<VectorXd>& cost_ = add_output<VectorXd>("cost", "cost of each joint's solution (N)", [this](VectorXd& v, Tick t) {
    per_joint(v, t, [](const VsaMpcOutput& o) { return o.stats.cost; });
  });
  Output<VectorXd>& solve_us_ = add_output<VectorXd>("solve_us", "wall time of the whole bank's solve this tick [us]",
                                                     [this](VectorXd& v, Tick t) {
                                                       solved(t);
                                                       v.setConstant(1, solve_us_value_);
                                                     });
  Output<VectorXd>& group_passes_ = add_output<VectorXd>(
      "group_passes", "backward passes of the lockstep groups this tick, summed (1): a group runs until its slowest "
      "lane stops, so this over the groups' count against the lanes' iterations is the lockstep's waste",
      [this](VectorXd& v, Tick t) {
        solved(t);
        v.setConstant(1, static_cast<double>(bank_->group_work().backward_passes));
      });
  Output<VectorXd>& group_rollouts_ = add_output<VectorXd>(
      "group_rollouts", "rollouts of the lockstep groups this tick, summed (1): the line searches' trials, at most "
      "max_line_search_steps per backward pass, so max_passes bounds them too", [this](VectorXd& v, Tick t) {
        solved(t);
        v.setConstant(1, static_cast<double>(bank_->group_work().rollouts));
      });
  Output<VectorXd>& faults_ = add_output<VectorXd>("faults", "1 where the joint's MPC holds a safe command (non-finite "
                                                   "input or failed solve), else 0 (N)", [this](VectorXd& v, Tick t) {
    per_joint(v, t, [](const VsaMpcOutput& o) { return o.fault ? 1.0 : 0.0; });
  });
  Output<bool>& fault_ = add_output<bool>("fault", "true: some joint's MPC holds a safe command", [this](bool& b, Tick t) {
    solved(t);
    b = false;
    for (int j = 0; j < size(); ++j) b = b || bank_->output(j).fault;
  });
};

}  // namespace

void register_mpc_bank(EntityFactory& factory) {
  factory.add<VsaMpcBankEntity>("VsaMpcBank", "the DDP-based MPCs of a robot's VSA joints, solved in SIMD lockstep");
}

}  // namespace sotvsa::vsa
