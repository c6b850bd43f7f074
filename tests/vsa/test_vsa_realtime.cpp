// The per-tick path allocates nothing: tests/support's AllocationCounter (which replaces
// the global operator new of this binary) counts heap allocations while the test runs many closed-loop ticks (MPC + plant, both actuators,
// free and fixed stiffness, through pulses and a NaN input) between two counts.
#include "allocation_counter.hpp"
#include "vsa/math/awas_model.hpp"
#include "vsa/math/joint_loop.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/sea_model.hpp"
#include "vsa/math/vsa_mpc_bank.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <new>
#include <vector>


using namespace sotvsa::vsa;

TEST(RealTime, TheCounterSeesAnAllocation) {
  sotvsa::test::AllocationCounter counter;
  void* p = ::operator new(16);  // an explicit call: not elidable like a new-expression
  ::operator delete(p);
  EXPECT_GT(counter.count(), 0);  // otherwise the test below proves nothing
}

TEST(RealTime, ClosedLoopTicksAllocateNothing) {
  AwasModel awas;
  MaccepaModel maccepa;
  VsaMpcSettings sa, sm;
  sa.weights = default_weights(awas);
  sm.weights = default_weights(maccepa);
  sm.disturbance_observer_rate = 1000.0;  // and the torque-offset observer
  JointLoop a(awas, sa), m(maccepa, sm);  // configuration may allocate
  a.reset(0.0, 0.06);
  m.reset(0.0, 0.1);
  sotvsa::test::AllocationCounter counter;
  for (int i = 0; i < 3000; ++i) {
    const double t = i * 1e-4;
    const double ref = (std::fmod(t, 0.02) < 0.01) ? 10.0 : -5.0;
    const double k_ref = i < 1500 ? std::nan("") : 700.0;
    a.step(ref, k_ref, t > 0.15 ? 5.0 : 0.0);
    m.step(i == 2000 ? std::nan("") : ref, std::nan(""), 0.0, 0.0, t > 0.1 ? 3.0 : 0.0);  // a fault path too
  }
  EXPECT_EQ(counter.count(), 0) << "heap allocations during 6000 MPC ticks";
}

TEST(RealTime, BankTicksAllocateNothing) {
  // The lockstep bank (lane groups, and a scalar joint: full-Newton Hessians cannot
  // share lanes) through pulses, a stiffness reference and a NaN input.
  AwasModel awas;
  MaccepaModel maccepa;
  SeaModel sea;
  std::vector<const ActuatorModel*> models = {&awas, &awas, &maccepa, &awas, &maccepa, &awas, &sea};
  std::vector<VsaMpcSettings> settings(models.size());
  for (std::size_t j = 0; j < models.size(); ++j) settings[j].weights = default_weights(*models[j]);
  settings[5].weights.gauss_newton = false;
  settings[2].disturbance_observer_rate = settings[3].disturbance_observer_rate = 1000.0;
  // The baseline kernel, so that lanes are used on any CPU (kBest falls back to scalar
  // MPCs without AVX2); the AVX2 kernel's path is the same code.
  VsaMpcBank bank(models, settings, LaneInstructionSet::kBaseline);
  EXPECT_EQ(bank.lane_groups(), 3);  // AwAS, MACCEPA, SEA (through its callback)
  std::vector<ActuatorPlant> plants;
  for (const ActuatorModel* m : models) plants.emplace_back(*m, 1e-4);
  std::vector<VsaMpcInput> inputs(models.size());
  EXPECT_EQ(bank.scalar_joints(), 1);
  sotvsa::test::AllocationCounter counter;
  for (int i = 0; i < 2000; ++i) {
    const double ref = (std::fmod(i * 1e-4, 0.02) < 0.01) ? 10.0 : -5.0;
    for (std::size_t j = 0; j < models.size(); ++j) {
      const PlantOutput& y = plants[j].output();
      inputs[j].state = y.spring_state;
      inputs[j].link_rate = y.q_rate;
      inputs[j].link_accel = y.q_accel;
      inputs[j].measured_torque = y.torque;
      inputs[j].torque_ref = (j == 2 && i == 1000) ? std::nan("") : ref;
      inputs[j].stiffness_ref = (j == 1 && i > 1000) ? 700.0 : std::nan("");
    }
    bank.step(inputs);
    for (std::size_t j = 0; j < models.size(); ++j) plants[j].step(bank.output(static_cast<int>(j)).motor_accel, 0.0);
  }
  EXPECT_EQ(counter.count(), 0) << "heap allocations during 2000 bank ticks";
}
