// Pinning and prioritising a thread for a paced run, and saying once what the process may
// not do (not root, no CAP_SYS_NICE): the run goes on without it.
#pragma once

#include <pthread.h>
#include <sched.h>

#include <cstdio>
#include <cstring>
#include <string>

namespace sotvsa::detail {

// Touches the stack a tick may grow into, once, so that its growth is not a page fault
// inside a tick (with mlockall the touched pages stay). 256 KiB: far deeper than any
// tick's calls; the default thread stack is 8 MiB.
[[gnu::noinline]] inline void prefault_stack() {
  constexpr std::size_t kBytes = 256 * 1024, kPage = 4096;
  [[maybe_unused]] volatile unsigned char stack[kBytes];
  for (std::size_t i = 0; i < kBytes; i += kPage) stack[i] = 0;
}

// What a thread had before place_thread, to restore it.
struct ThreadPlacement {
  cpu_set_t cpus;
  int policy = SCHED_OTHER;
  sched_param param{};
  bool saved = false;
};

inline ThreadPlacement place_thread(pthread_t thread, int cpu, int priority, const std::string& who) {
  ThreadPlacement before;
  before.saved = pthread_getaffinity_np(thread, sizeof before.cpus, &before.cpus) == 0 &&
                 pthread_getschedparam(thread, &before.policy, &before.param) == 0;
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (const int err = pthread_setaffinity_np(thread, sizeof set, &set))
      std::fprintf(stderr, "note: %s cannot run on CPU %d (%s); it runs on any CPU\n", who.c_str(), cpu,
                   std::strerror(err));
  }
  if (priority > 0) {
    sched_param p{};
    p.sched_priority = priority;
    if (const int err = pthread_setschedparam(thread, SCHED_FIFO, &p))
      std::fprintf(stderr,
                   "note: %s cannot take SCHED_FIFO priority %d (%s: run as root or with CAP_SYS_NICE); it runs at "
                   "normal priority\n",
                   who.c_str(), priority, std::strerror(err));
  }
  return before;
}

inline void restore_thread(pthread_t thread, const ThreadPlacement& before) {
  if (!before.saved) return;
  pthread_setaffinity_np(thread, sizeof before.cpus, &before.cpus);
  pthread_setschedparam(thread, before.policy, &before.param);
}

}  // namespace sotvsa::detail
