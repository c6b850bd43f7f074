#include "allocation_counter.hpp"

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

// Counted where the heap is reached, not only at operator new: Eigen (and C code) take
// their memory from malloc directly. The C allocation functions of the process are
// replaced by forwarders to glibc's own (an executable's definitions take precedence
// over libc's for every library, plugins loaded later included); operator new goes
// through malloc, so each allocation is counted once.
extern "C" {
void* __libc_malloc(std::size_t n);
void* __libc_calloc(std::size_t count, std::size_t n);
void* __libc_realloc(void* p, std::size_t n);
void* __libc_memalign(std::size_t align, std::size_t n);
void __libc_free(void* p);
}

namespace {
thread_local long t_allocations = 0;      // malloc and friends: every heap allocation
thread_local long t_new_allocations = 0;  // operator new only
thread_local int t_counting = 0;

inline void count_one() {
  if (t_counting > 0) ++t_allocations;
}

void* allocate(std::size_t n, std::size_t align) {
  if (t_counting > 0) ++t_new_allocations;
  void* p = align > alignof(std::max_align_t) ? std::aligned_alloc(align, (n + align - 1) / align * align)
                                              : std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

extern "C" void* malloc(std::size_t n) {
  count_one();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t count, std::size_t n) {
  count_one();
  return __libc_calloc(count, n);
}
extern "C" void* realloc(void* p, std::size_t n) {
  count_one();
  return __libc_realloc(p, n);
}
extern "C" void* aligned_alloc(std::size_t align, std::size_t n) {
  count_one();
  return __libc_memalign(align, n);
}
extern "C" void* memalign(std::size_t align, std::size_t n) {
  count_one();
  return __libc_memalign(align, n);
}
extern "C" int posix_memalign(void** out, std::size_t align, std::size_t n) {
  count_one();
  void* p = __libc_memalign(align, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
extern "C" void free(void* p) { __libc_free(p); }

void* operator new(std::size_t n) { return allocate(n, 0); }
void* operator new[](std::size_t n) { return allocate(n, 0); }
void* operator new(std::size_t n, std::align_val_t a) { return allocate(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return allocate(n, static_cast<std::size_t>(a)); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (t_counting > 0) ++t_new_allocations;
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  if (t_counting > 0) ++t_new_allocations;
  return std::malloc(n ? n : 1);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace sotvsa::test {

AllocationCounter::AllocationCounter() : start_(t_allocations), new_start_(t_new_allocations) { ++t_counting; }
AllocationCounter::~AllocationCounter() { stop(); }
void AllocationCounter::stop() {
  if (!counting_) return;
  --t_counting;
  counting_ = false;
  end_ = t_allocations;
  new_end_ = t_new_allocations;
}
long AllocationCounter::count() {
  stop();
  return end_ - start_;
}
long AllocationCounter::operator_new_count() {
  stop();
  return new_end_ - new_start_;
}

}  // namespace sotvsa::test
