// The per-tick path allocates nothing: this binary replaces the global operator new to
// count heap allocations, and runs many closed-loop ticks (MPC + plant, both actuators,
// free and fixed stiffness, through pulses and a NaN input) between two counts.
#include "vsa/math/awas_model.hpp"
#include "vsa/math/joint_loop.hpp"
#include "vsa/math/maccepa_model.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

using namespace sotvsa::vsa;

TEST(RealTime, TheCounterSeesAnAllocation) {
  const long before = g_allocations.load();
  void* p = ::operator new(16);  // an explicit call: not elidable like a new-expression
  ::operator delete(p);
  EXPECT_GT(g_allocations.load(), before);  // otherwise the test below proves nothing
}

TEST(RealTime, ClosedLoopTicksAllocateNothing) {
  AwasModel awas;
  MaccepaModel maccepa;
  VsaMpcSettings sa, sm;
  sa.weights = default_weights(awas);
  sm.weights = default_weights(maccepa);
  JointLoop a(awas, sa), m(maccepa, sm);  // configuration may allocate
  a.reset(0.0, 0.06);
  m.reset(0.0, 0.1);
  const long before = g_allocations.load();
  for (int i = 0; i < 3000; ++i) {
    const double t = i * 1e-4;
    const double ref = (std::fmod(t, 0.02) < 0.01) ? 10.0 : -5.0;
    const double k_ref = i < 1500 ? std::nan("") : 700.0;
    a.step(ref, k_ref, t > 0.15 ? 5.0 : 0.0);
    m.step(i == 2000 ? std::nan("") : ref);  // a fault path too
  }
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0) << "heap allocations during 6000 MPC ticks";
}
