// The tuning every MPC entity shares (VsaMpc, VsaMpcBank): the horizon, the iteration
// cap, the cap on backward passes per tick (a bounded tick), the bandwidth the default weights are sized for, the stiffness weight used where
// K_ref is given, the stiffness motor's acceleration-barrier curvature, and the
// link-acceleration feed-forward, the torque-offset observer's rate. One place for their names,
// checks and meaning; each entity rebuilds its solvers in configure().
#pragma once

#include "vsa/math/vsa_mpc.hpp"

#include "sotvsa/kernel/entity.hpp"

#include <cstdint>
#include <initializer_list>
#include <limits>
#include <span>
#include <string>

namespace sotvsa::vsa {

class MpcTuningEntity : public Entity {
protected:
  MpcTuningEntity(Graph& g, std::string name, std::string class_name, std::string doc);

  // Called after any tuning parameter changed: rebuild the solvers with settings_for().
  virtual void configure() = 0;
  // One joint's MPC settings at the graph's dt (free stiffness: w_K = 0 until a finite
  // K_ref arrives).
  VsaMpcSettings settings_for(const ActuatorModel& model) const;
  // The stiffness weight where K_ref is finite: w_K, or by default 10 / K0^2 (K0 the
  // stiffness at the model's nominal point: a 10 % error costs like ~0.3 N m).
  double stiffness_weight_for(const ActuatorModel& model) const;

  // An input whose value arrived with the wrong size (from a source of unfixed size: the
  // entity checks sizes itself, so that a wrong one is a fault that keeps the graph
  // running, not an exception in the tick).
  struct InputSize {
    const InputBase& input;
    Eigen::Index given, expected;
  };
  // True when every input has its expected size; else remembers the first that does not
  // for size_fault(). Allocates nothing: called every tick.
  bool inputs_sized(std::initializer_list<InputSize> inputs);
  // What diagnosis() says about the last solve's input sizes: "" when they fitted.
  std::string size_fault() const;

  // The inputs of the MPCs, one value per joint each but x (four per joint: x1, x2, x1',
  // x2'), as every MPC entity declares them (with its own help texts).
  struct MpcInputs {
    Input<Eigen::VectorXd>& x;
    Input<Eigen::VectorXd>& tau_ref;
    Input<Eigen::VectorXd>& K_ref;
    Input<Eigen::VectorXd>& dq;
    Input<Eigen::VectorXd>& ddq;
    Input<Eigen::VectorXd>& tau_ref_rate;
    Input<Eigen::VectorXd>& K_ref_rate;
    Input<Eigen::VectorXd>& tau;
  };
  // Their shapes for n joints, the entity checking the sizes (a value of another size is a
  // fault that keeps the graph running), and the defaults of the optional ones (back on
  // unplug): K_ref NaN (free stiffness), ddq and the rates 0, tau NaN (no measurement).
  // The measured link rate dq is a zero placeholder until plugged.
  void size_mpc_inputs(const MpcInputs& in, Eigen::Index n);
  // Reads them at tick t into the solvers' inputs, one per joint (the link-acceleration
  // feed-forward only with `feedforward`). Where a size is wrong every joint's state and
  // torque reference are NaN (a non-finite input: each MPC faults) and false is returned.
  // Allocates nothing.
  bool read_mpc_inputs(const MpcInputs& in, Tick t, std::span<VsaMpcInput> joints);

  std::int64_t horizon_ = 25, max_iterations_ = 50, max_passes_ = 0;
  double bandwidth_ = 1000.0;
  double stiffness_weight_ = std::numeric_limits<double>::quiet_NaN();
  double accel_curvature_ = VsaCostWeights{}.accel_barrier_curvature[1];
  bool feedforward_ = true;
  double observer_rate_ = 0.0;

private:
  const InputBase* wrong_input_ = nullptr;
  Eigen::Index wrong_given_ = 0, wrong_expected_ = 0;
};

}  // namespace sotvsa::vsa
