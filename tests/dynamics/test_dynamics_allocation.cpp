// No heap allocation after the model is loaded: every algorithm runs in the Data built
// beforehand. This program replaces the global operator new to count allocations while a
// flag is set around the calls (noinline keeps g++ from pairing an inlined free with a
// new-expression and warning -Wmismatched-new-delete).
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "dynamics/math/aba.hpp"
#include "dynamics/math/center_of_mass.hpp"
#include "dynamics/math/centroidal.hpp"
#include "dynamics/math/cholesky.hpp"
#include "dynamics/math/configuration.hpp"
#include "dynamics/math/crba.hpp"
#include "dynamics/math/energy.hpp"
#include "dynamics/math/jacobian.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/rnea.hpp"
#include "robots.hpp"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace

[[gnu::noinline]] void* operator new(std::size_t n) {
  if (counting) ++allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void* operator new[](std::size_t n) { return operator new(n); }
[[gnu::noinline]] void* operator new(std::size_t n, std::align_val_t al) {
  if (counting) ++allocations;
  const std::size_t a = static_cast<std::size_t>(al);
  if (void* p = std::aligned_alloc(a, (n + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void* operator new[](std::size_t n, std::align_val_t al) { return operator new(n, al); }
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace sotvsa::dynamics::test {
namespace {

using AllocationOn = RobotTest;
SOTVSA_ON_ROBOTS(AllocationOn);

TEST_P(AllocationOn, CountingWorks) {
  allocations = 0;
  counting = true;
  auto* p = new Eigen::VectorXd(10);
  counting = false;
  delete p;
  EXPECT_GE(allocations.load(), 1);
}

TEST_P(AllocationOn, NoAlgorithmAllocatesAfterTheModelIsLoaded) {
  randomize();
  const Model& m = *model;
  Data& d = *data;
  Eigen::MatrixXd J(6, m.nv), Mi(m.nv, 3);
  Eigen::VectorXd q1(m.nq), dv(m.nv), y(m.nv);
  const int frame = m.frame_id("r_sole");
  Mi.setRandom();
  allocations = 0;
  counting = true;
  forward_kinematics(m, d, q);
  forward_kinematics(m, d, q, v);
  forward_kinematics(m, d, q, v, a);
  update_frame_placements(m, d);
  frame_velocity(m, d, frame, ReferenceFrame::local);
  frame_classical_acceleration(m, d, frame, ReferenceFrame::local_world_aligned);
  compute_joint_jacobians(m, d, q);
  frame_jacobian(m, d, frame, ReferenceFrame::local, J);
  compute_frame_jacobian(m, d, q, frame, ReferenceFrame::local_world_aligned, J);
  frame_jacobian_drift(m, d, q, v, frame, ReferenceFrame::local_world_aligned);
  rnea(m, d, q, v, a);
  nonlinear_effects(m, d, q, v);
  generalized_gravity(m, d, q);
  crba(m, d, q);
  factorize_mass_matrix(m, d);
  y = a;
  solve_mass_matrix(m, d, y);
  solve_mass_matrix_columns(m, d, Mi);
  multiply_mass_matrix(m, d, a, y);
  aba(m, d, q, v, a);
  forward_dynamics_cholesky(m, d, q, v, a);
  center_of_mass(m, d, q);
  center_of_mass(m, d, q, v, a);
  jacobian_center_of_mass(m, d, q);
  center_of_mass_drift(m, d, q, v);
  centroidal_momentum_matrix(m, d, q, v);
  centroidal_momentum_rate(m, d, q, v, a);
  centroidal_momentum_drift(m, d, q, v);
  kinetic_energy(m, d, q, v);
  potential_energy(m, d, q);
  integrate(m, q, v, q1);
  difference(m, q, q1, dv);
  clamp_to_limits(m, q1);
  normalize(m, q1);
  counting = false;
  EXPECT_EQ(allocations.load(), 0);
}

}  // namespace
}  // namespace sotvsa::dynamics::test
