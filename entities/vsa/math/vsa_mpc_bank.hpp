// The MPCs of a whole robot's VSA joints, grouped four by four into lockstep solves.
//
// One idea: the joints are independent problems, so the bank is only bookkeeping: it
// puts each joint into the first group of VsaMpcLanes it can share (same spring law,
// horizon, dt and DDP settings), up to four per group, in joint order; a joint that no
// group can take (full-Newton Hessians) gets a plain VsaMpc. Each joint's output is what
// its own VsaMpc::step would give (test_vsa_mpc_lanes).
//
// Lanes are used where they pay: with the AVX2 kernel (kBest on a CPU that has it, 1.7x
// faster than scalar MPCs on bench_vsa's 30-joint bank). The baseline kernel handles
// a 4-wide vector as two SSE2 halves with twice the register pressure and is slower
// than the scalar MPC, so kBest on an older CPU gives every joint a scalar VsaMpc;
// kBaseline forces it (tests), kScalar forces scalar MPCs (comparisons).
//
// A bounded tick: VsaMpcSettings::max_passes caps each group's backward passes per tick
// (each followed by at most max_line_search_steps rollouts), so a tick costs at most
// lane_groups() x max_passes of them (and as many per scalar joint), a count that keeps
// runs bit-identical whatever the timing. A group of one joint under the cap is its
// scalar MPC under it; in a group of four the lanes share the group's count.
#pragma once

#include "vsa/math/vsa_mpc_lanes.hpp"

#include <memory>
#include <span>
#include <vector>

namespace sotvsa::vsa {

class VsaMpcBank {
 public:
  // One joint per (model, settings); throws std::invalid_argument for mismatched sizes,
  // a null model or settings VsaMpc refuses. The models must outlive the bank.
  VsaMpcBank(std::span<const ActuatorModel* const> models, std::span<const VsaMpcSettings> settings,
             LaneInstructionSet isa = LaneInstructionSet::kBest);
  ~VsaMpcBank();

  int size() const { return static_cast<int>(slots_.size()); }
  int lane_groups() const { return static_cast<int>(groups_.size()); }
  int scalar_joints() const { return static_cast<int>(scalar_.size()); }
  const char* instruction_set() const;

  // One tick of every joint: inputs.size() == size() (a shorter span ticks the joints it
  // covers). Allocation-free, exception-free.
  void step(std::span<const VsaMpcInput> inputs);
  // The same tick as independent items, for threads to share: step() is step_item(i) for
  // every i < work_items(), in any order and on any thread (item i writes only its lane
  // group's or scalar joint's memory, and reads `inputs` and the models).
  int work_items() const { return lane_groups() + scalar_joints(); }
  void step_item(int item, std::span<const VsaMpcInput> inputs);
  const VsaMpcOutput& output(int joint) const;
  // What the lockstep groups did in the last tick, summed over them (backward passes and
  // rollouts of whole groups: a group runs until its last lane stops, or max_passes).
  lane_kernel::KernelWork group_work() const;

  void reset();
  void set_stiffness_weights(int joint, double running, double terminal);

 private:
  struct Slot {
    int group;  // index into groups_, or -1: scalar_[lane]
    int lane;
  };
  struct Group {
    std::unique_ptr<VsaMpcLanes> lanes;
    std::vector<int> joints;
    std::array<VsaMpcInput, VsaMpcLanes::kWidth> inputs{};
  };
  std::vector<Slot> slots_;
  std::vector<Group> groups_;
  std::vector<std::unique_ptr<VsaMpc>> scalar_;
  std::vector<int> scalar_joints_;
};

}  // namespace sotvsa::vsa
