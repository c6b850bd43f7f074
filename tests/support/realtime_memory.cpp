#include "realtime_memory.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <fstream>
#include <string>

#ifndef MADV_POPULATE_READ
#define MADV_POPULATE_READ 22  // Linux 5.14
#endif

namespace sotvsa::test {
namespace {

// As the kernel's prefault_stack (kernel/src/thread_placement.hpp), which a paced run calls.
[[gnu::noinline]] void touch_stack(std::size_t bytes) {
  constexpr std::size_t kPage = 4096;
  constexpr std::size_t kMax = 256 * 1024;
  [[maybe_unused]] volatile unsigned char stack[kMax];
  for (std::size_t i = 0; i < bytes && i < kMax; i += kPage) stack[i] = 0;
}

}  // namespace

long map_like_a_realtime_run() {
  const auto page = static_cast<unsigned long>(sysconf(_SC_PAGESIZE));
  std::ifstream maps("/proc/self/maps");
  std::string line;
  long pages = 0;
  while (std::getline(maps, line)) {
    unsigned long begin = 0, end = 0, offset = 0, inode = 0;
    char perms[5] = {}, device[16] = {};
    if (std::sscanf(line.c_str(), "%lx-%lx %4s %lx %15s %lu", &begin, &end, perms, &offset, device, &inode) != 6)
      continue;
    if (inode == 0 || perms[0] != 'r') continue;  // anonymous memory: the warm-up wrote what a tick writes
    // MADV_POPULATE_READ maps the range as read faults would, and stops with an error
    // (not SIGBUS) at a page past the file's end.
    if (madvise(reinterpret_cast<void*>(begin), end - begin, MADV_POPULATE_READ) != 0 && errno == EINVAL &&
        perms[2] == 'x') {
      // A kernel without it: read the code pages (an executable mapping is the file's).
      for (unsigned long a = begin; a < end; a += page) (void)*reinterpret_cast<const volatile char*>(a);
    }
    pages += static_cast<long>((end - begin) / page);
  }
  touch_stack(256 * 1024);
  return pages;
}

}  // namespace sotvsa::test
