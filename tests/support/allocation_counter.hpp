// Counting the heap allocations a piece of code makes, for the real-time tests.
//
// Linking sotvsa_test_support replaces the process's malloc family (forwarders to glibc's
// own) and the global operator new/delete of the test program (plugins loaded at run time
// resolve to them too), so every heap allocation is seen, Eigen's (which take malloc
// directly) included. Under ASan or TSan, which own the heap, it counts through the
// sanitizer's allocation hook instead, with the same effect. Only allocations made by the thread that holds an
// AllocationCounter, while it is counting, are counted: writer threads (tracer, LCM) may
// allocate outside the tick without spoiling the count.
//
// To find a counted allocation, run the test with SOTVSA_TRACE_ALLOCATIONS=1: each one
// prints a backtrace to stderr (pipe it through c++filt).
#pragma once

namespace sotvsa::test {

class AllocationCounter {
public:
  AllocationCounter();   // starts counting on this thread
  ~AllocationCounter();  // stops
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  // Heap allocations on this thread since construction; stops counting.
  long count();

private:
  void stop();
  long start_;
  long end_ = 0;
  bool counting_ = true;
};

// The heap allocations fn() makes on this thread, e.g.
//   EXPECT_EQ(allocations_during([&] { for (int i = 0; i < 1000; ++i) graph.step(); }), 0);
template <class Fn>
long allocations_during(Fn&& fn) {
  AllocationCounter counter;
  fn();
  return counter.count();
}

}  // namespace sotvsa::test
