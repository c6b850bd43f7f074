// Up to four joints' MPCs solved in lockstep: the VsaMpc of each joint (inputs, bounds,
// faults, safe plans: vsa_mpc.hpp) with one shared solver that does the four DDP solves
// with the same vector instructions (vsa_lane_kernel.hpp).
//
// One idea: a joint's tick is the same arithmetic whatever its numbers, so four joints
// cost little more than one when each lives in one lane of a 4-wide vector. Each lane
// follows the scalar MPC's algorithm exactly (same steps, same stopping tests, per
// lane); a converged lane waits for the group's last one. test_vsa_mpc_lanes checks the
// lanes against scalar VsaMpc objects on the same inputs.
//
// A group holds joints whose solves can share instructions: the same spring law (AwAS,
// MACCEPA, or any other model, evaluated lane by lane through its virtual evaluate), the
// same horizon, dt and DDP settings, Gauss-Newton Hessians (can_share_lanes). Model
// parameters, weights, limits and references may differ per lane. VsaMpcBank groups a
// whole robot's joints.
#pragma once

#include "vsa/math/vsa_lane_kernel.hpp"
#include "vsa/math/vsa_mpc.hpp"

#include <array>
#include <memory>
#include <span>

namespace sotvsa::vsa {

// Which compiled copy of the kernel to run: the best this CPU supports, or the baseline
// (tests compare both against the scalar MPC). For VsaMpcBank also: no lanes at all.
enum class LaneInstructionSet { kBest, kBaseline, kScalar };

class VsaMpcLanes {
 public:
  static constexpr int kWidth = lane_kernel::kLanes;

  // One lane per (model, settings) pair, 1 to 4 of them. Throws std::invalid_argument if
  // the sizes are wrong, a pair cannot share the group (can_share_lanes with lane 0), or
  // VsaMpc refuses the settings. The models must outlive this object.
  VsaMpcLanes(std::span<const ActuatorModel* const> models, std::span<const VsaMpcSettings> settings,
              LaneInstructionSet isa = LaneInstructionSet::kBest);
  ~VsaMpcLanes();
  VsaMpcLanes(const VsaMpcLanes&) = delete;
  VsaMpcLanes& operator=(const VsaMpcLanes&) = delete;

  // Can a joint with (model b, settings sb) join a group whose lane 0 is (a, sa)?
  static bool can_share_lanes(const ActuatorModel& a, const VsaMpcSettings& sa, const ActuatorModel& b,
                              const VsaMpcSettings& sb);
  // Is this joint solvable in lanes at all (Gauss-Newton Hessians)?
  static bool supports(const VsaMpcSettings& settings) { return settings.weights.gauss_newton; }
  // The best instruction set of the kernel on this CPU: "avx2+fma" or "baseline".
  static const char* best_instruction_set();
  // The one this object runs.
  const char* instruction_set() const { return avx2_ ? "avx2+fma" : "baseline"; }

  int size() const { return size_; }
  // Forget every lane's warm start.
  void reset();
  // VsaMpc::seed for one lane. This and set_stiffness_weights throw std::out_of_range
  // for a lane outside [0, size()).
  void seed(int lane, std::span<const Eigen::Vector2d> plan);
  void set_stiffness_weights(int lane, double running, double terminal);

  // One tick of every lane: inputs.size() == size(). Allocation-free, exception-free;
  // each lane's output is what its VsaMpc::step would give (finite, faults flagged).
  void step(std::span<const VsaMpcInput> inputs);

  const VsaMpcOutput& output(int lane) const { return mpc(lane).output(); }
  // The lane's MPC (settings, problem); its own solver is not used.
  const VsaMpc& mpc(int lane) const { return *mpcs_[lane]; }
  // The group's work in the last tick (backward passes, rollouts): the lanes' own
  // statistics count their own iterations; the group runs until its last lane stops.
  // None if the last tick solved no lane (every input non-finite).
  const lane_kernel::KernelWork& group_work() const;
  // The last solve's predicted trajectory of a lane (t = 0 .. horizon); after a failed
  // solve, that of the fallback rollout (VsaMpc::predicted_torque differs there).
  double predicted_torque(int lane, int t) const;
  double predicted_stiffness(int lane, int t) const;

 private:
  void fill_problem(int lane, const VsaMpcInput& input, lane_kernel::LaneProblem& problem) const;
  void check_lane(int lane, const char* what) const;  // throws std::out_of_range

  int size_ = 0;
  std::array<std::unique_ptr<VsaMpc>, kWidth> mpcs_;
  std::unique_ptr<lane_kernel::Kernel> kernel_;
  std::unique_ptr<std::array<lane_kernel::LaneProblem, kWidth>> problems_;
  std::unique_ptr<std::array<lane_kernel::LaneResult, kWidth>> results_;
  std::array<Eigen::Vector2d, VsaProblem::max_horizon> plan_{};
  std::array<const ActuatorModel*, kWidth> models_{};
  lane_kernel::SpringLaw law_{};
  bool avx2_ = false;
  bool solved_ = false;  // the last step() ran the kernel (group_work is its work)
};

}  // namespace sotvsa::vsa
