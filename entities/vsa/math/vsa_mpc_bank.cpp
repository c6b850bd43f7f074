#include "vsa/math/vsa_mpc_bank.hpp"

#include <stdexcept>
#include <string>
#include <string_view>

namespace sotvsa::vsa {

VsaMpcBank::VsaMpcBank(std::span<const ActuatorModel* const> models, std::span<const VsaMpcSettings> settings,
                       LaneInstructionSet isa) {
  if (models.size() != settings.size()) {
    throw std::invalid_argument("VsaMpcBank: " + std::to_string(models.size()) + " models but " +
                                std::to_string(settings.size()) + " settings (one per joint)");
  }
  slots_.resize(models.size());
  const bool use_lanes = isa == LaneInstructionSet::kBaseline ||
                         (isa == LaneInstructionSet::kBest &&
                          std::string_view(VsaMpcLanes::best_instruction_set()) != "baseline");
  // Group membership first (VsaMpcLanes takes its lanes at construction).
  std::vector<std::vector<int>> members;
  for (int j = 0; j < static_cast<int>(models.size()); ++j) {
    if (models[j] == nullptr) throw std::invalid_argument("VsaMpcBank: joint " + std::to_string(j) + " has no model");
    if (!use_lanes || !VsaMpcLanes::supports(settings[j])) {
      slots_[j] = Slot{-1, static_cast<int>(scalar_.size())};
      scalar_.push_back(std::make_unique<VsaMpc>(*models[j], settings[j]));
      scalar_joints_.push_back(j);
      continue;
    }
    int g = 0;
    for (; g < static_cast<int>(members.size()); ++g) {
      const int first = members[g][0];
      if (members[g].size() < VsaMpcLanes::kWidth &&
          VsaMpcLanes::can_share_lanes(*models[first], settings[first], *models[j], settings[j])) {
        break;
      }
    }
    if (g == static_cast<int>(members.size())) members.emplace_back();
    slots_[j] = Slot{g, static_cast<int>(members[g].size())};
    members[g].push_back(j);
  }
  for (const std::vector<int>& joints : members) {
    std::vector<const ActuatorModel*> group_models;
    std::vector<VsaMpcSettings> group_settings;
    for (int j : joints) {
      group_models.push_back(models[j]);
      group_settings.push_back(settings[j]);
    }
    Group group;
    group.lanes = std::make_unique<VsaMpcLanes>(group_models, group_settings, isa);
    group.joints = joints;
    groups_.push_back(std::move(group));
  }
}

VsaMpcBank::~VsaMpcBank() = default;

const char* VsaMpcBank::instruction_set() const {
  return groups_.empty() ? "scalar" : groups_[0].lanes->instruction_set();
}

void VsaMpcBank::step(std::span<const VsaMpcInput> inputs) {
  for (int i = 0; i < work_items(); ++i) step_item(i, inputs);
}

void VsaMpcBank::step_item(int item, std::span<const VsaMpcInput> inputs) {
  const int n = static_cast<int>(inputs.size());
  if (item < lane_groups()) {
    Group& g = groups_[static_cast<std::size_t>(item)];
    int count = 0;
    for (int j : g.joints) {
      if (j >= n) break;
      g.inputs[count++] = inputs[j];
    }
    g.lanes->step(std::span<const VsaMpcInput>(g.inputs.data(), count));  // none: it says it solved nothing
    return;
  }
  const int s = item - lane_groups();
  const int j = scalar_joints_[static_cast<std::size_t>(s)];
  if (j < n) scalar_[static_cast<std::size_t>(s)]->step(inputs[j]);
}

lane_kernel::KernelWork VsaMpcBank::group_work() const {
  lane_kernel::KernelWork total;
  for (const Group& g : groups_) {
    total.backward_passes += g.lanes->group_work().backward_passes;
    total.rollouts += g.lanes->group_work().rollouts;
  }
  return total;
}

const VsaMpcOutput& VsaMpcBank::output(int joint) const {
  const Slot& s = slots_[joint];
  return s.group < 0 ? scalar_[s.lane]->output() : groups_[s.group].lanes->output(s.lane);
}

void VsaMpcBank::reset() {
  for (Group& g : groups_) g.lanes->reset();
  for (auto& m : scalar_) m->reset();
}

void VsaMpcBank::set_stiffness_weights(int joint, double running, double terminal) {
  if (joint < 0 || joint >= size()) {
    throw std::out_of_range("VsaMpcBank::set_stiffness_weights: joint " + std::to_string(joint) + " outside [0, " +
                            std::to_string(size()) + ")");
  }
  const Slot& s = slots_[joint];
  if (s.group < 0) {
    scalar_[s.lane]->set_stiffness_weights(running, terminal);
  } else {
    groups_[s.group].lanes->set_stiffness_weights(s.lane, running, terminal);
  }
}

}  // namespace sotvsa::vsa
