// Counting the heap allocations a piece of code makes, for the real-time tests.
//
// Linking sotvsa_test_support replaces the global operator new/delete of the test program
// (plugins loaded at run time resolve to it too). Only allocations made by the thread
// that holds an AllocationCounter, while it is counting, are counted: writer threads
// (tracer, LCM) may allocate outside the tick without spoiling the count.
#pragma once

namespace sotvsa::test {

class AllocationCounter {
public:
  AllocationCounter();   // starts counting on this thread
  ~AllocationCounter();  // stops
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  // Allocations on this thread since construction; stops counting.
  long count();

private:
  long start_;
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
