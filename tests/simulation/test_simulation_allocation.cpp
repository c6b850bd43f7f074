// A step allocates nothing: in flight, landing, standing, sliding, under an external
// wrench, and when it reports a divergence; nor does reading the monitors.
// tests/support's AllocationCounter counts what this thread allocates.
#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "humanoid.hpp"

namespace sotvsa::simulation::test {
namespace {

TEST(Allocation, StepsAndMonitorsAllocateNothing) {
  SimulatorSettings settings;
  settings.substeps = 2;
  WholeBodySimulator sim = humanoid_simulator(settings);
  const Eigen::VectorXd q0 = half_sitting(sim.model(), 0.005);
  sim.set_state(q0, Eigen::VectorXd::Zero(sim.nv()));
  JointPd pd(sim, q0);
  Eigen::VectorXd jq(sim.na()), jv(sim.na()), tau(sim.na());
  Vector6d push = Vector6d::Zero();
  push[0] = 2000;  // far above mu m g: the feet slide and the robot falls
  long allocations = 0;
  bool touched = false, slipped = false;
  {
    sotvsa::test::AllocationCounter counter;
    for (int s = 0; s < 2000; ++s) {  // flight, landing, standing
      pd.torques(sim, jq, jv, tau);
      sim.step(tau);
      if (s % 50 == 0) sim.monitors();
      for (int i = 0; i < sim.npoints(); ++i) touched |= sim.point_mode(i) != ContactMode::separated;
    }
    for (int s = 0; s < 300; ++s) {  // shoved
      pd.torques(sim, jq, jv, tau);
      sim.step(tau, push);
      for (int i = 0; i < sim.npoints(); ++i) slipped |= sim.point_mode(i) == ContactMode::slip;
    }
    tau[0] = std::nan("");
    sim.step(tau);  // diverges: reported, not thrown
    allocations = counter.count();
  }
  EXPECT_TRUE(touched);
  EXPECT_TRUE(slipped);
  EXPECT_EQ(sim.status(), SimulationStatus::diverged);
  EXPECT_EQ(allocations, 0);
}

}  // namespace
}  // namespace sotvsa::simulation::test
