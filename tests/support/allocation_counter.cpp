#include "allocation_counter.hpp"

#include <execinfo.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

// Counted where the heap is reached, not only at operator new: Eigen (and C code) take
// their memory from malloc directly.
//
// In a plain build the C allocation functions of the process are replaced by forwarders
// to glibc's own (an executable's definitions take precedence over libc's for every
// library, plugins loaded later included); operator new goes through malloc, so each
// allocation is counted once.
//
// Under ASan or TSan the sanitizer owns the heap: replacing malloc would bypass it (and
// crashes during its start-up, before glibc's allocator is usable). The sanitizer's
// allocator calls a hook on every allocation instead (malloc family and operator new
// alike), which is where it is counted.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SOTVSA_COUNT_THROUGH_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define SOTVSA_COUNT_THROUGH_SANITIZER 1
#endif
#endif

#ifdef SOTVSA_COUNT_THROUGH_SANITIZER
#if __has_include(<sanitizer/allocator_interface.h>)
#include <sanitizer/allocator_interface.h>
#else
// GCC's libasan and libtsan export the hook but GCC installs no header declaring it
// (clang's allocator_interface.h does): the declaration, as compiler-rt has it.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                          void (*free_hook)(const volatile void*));
#endif
#endif

#ifndef SOTVSA_COUNT_THROUGH_SANITIZER
extern "C" {
void* __libc_malloc(std::size_t n);
void* __libc_calloc(std::size_t count, std::size_t n);
void* __libc_realloc(void* p, std::size_t n);
void* __libc_memalign(std::size_t align, std::size_t n);
void* __libc_valloc(std::size_t n);
void* __libc_pvalloc(std::size_t n);
void __libc_free(void* p);
}
#endif

namespace {
thread_local long t_allocations = 0;  // malloc and friends: every heap allocation
thread_local int t_counting = 0;

thread_local bool t_tracing = false;  // inside trace_one: its own allocations are not traced

// SOTVSA_TRACE_ALLOCATIONS=1 prints a raw backtrace to stderr for every counted
// allocation, to find the one a real-time test reports (pipe through c++filt; build with
// -g and use addr2line for lines). Read once: getenv may not be called from malloc.
bool tracing_requested() {
  static const bool requested = [] {
    const char* v = std::getenv("SOTVSA_TRACE_ALLOCATIONS");
    return v && *v && *v != '0';
  }();
  return requested;
}

void trace_one() {
  if (t_tracing) return;
  t_tracing = true;
  void* frames[24];
  const int n = backtrace(frames, 24);
  static const char header[] = "-- heap allocation while counting:\n";
  [[maybe_unused]] ssize_t w = write(2, header, sizeof header - 1);
  backtrace_symbols_fd(frames, n, 2);
  t_tracing = false;
}

inline void count_one() {
  // Not what trace_one's own backtrace() allocates (its first call loads libgcc_s).
  if (t_counting > 0 && !t_tracing) {
    ++t_allocations;
    if (tracing_requested()) trace_one();
  }
}

#ifdef SOTVSA_COUNT_THROUGH_SANITIZER
// Called by the sanitizer's allocator, on the allocating thread, for every allocation.
void on_sanitizer_malloc(const volatile void*, std::size_t) { count_one(); }
void on_sanitizer_free(const volatile void*) {}

void install_hooks_once() {
  static const bool installed = __sanitizer_install_malloc_and_free_hooks(on_sanitizer_malloc, on_sanitizer_free);
  if (!installed) {
    static const char msg[] = "allocation_counter: the sanitizer refused its allocation hooks (too many installed)\n";
    [[maybe_unused]] ssize_t w = write(2, msg, sizeof msg - 1);
    std::abort();  // a counter that counts nothing would pass every allocation test
  }
}
}  // namespace
#else
void install_hooks_once() {}

// operator new goes through the counted malloc family.
void* allocate(std::size_t n, std::size_t align) {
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
extern "C" void* valloc(std::size_t n) {
  count_one();
  return __libc_valloc(n);
}
extern "C" void* pvalloc(std::size_t n) {
  count_one();
  return __libc_pvalloc(n);
}
extern "C" void free(void* p) { __libc_free(p); }

void* operator new(std::size_t n) { return allocate(n, 0); }
void* operator new[](std::size_t n) { return allocate(n, 0); }
void* operator new(std::size_t n, std::align_val_t a) { return allocate(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return allocate(n, static_cast<std::size_t>(a)); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return std::malloc(n ? n : 1); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return std::malloc(n ? n : 1); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#endif

namespace sotvsa::test {

AllocationCounter::AllocationCounter() : start_(t_allocations) {
  install_hooks_once();
  // Read the environment here, not first inside malloc, and make backtrace()'s first,
  // allocating call (it loads libgcc_s) before counting starts.
  if (tracing_requested()) {
    static const bool primed = [] {
      void* frame[1];
      return backtrace(frame, 1) >= 0;
    }();
    (void)primed;
  }
  ++t_counting;
}
AllocationCounter::~AllocationCounter() { stop(); }
void AllocationCounter::stop() {
  if (!counting_) return;
  --t_counting;
  counting_ = false;
  end_ = t_allocations;
}
long AllocationCounter::count() {
  stop();
  return end_ - start_;
}

}  // namespace sotvsa::test
