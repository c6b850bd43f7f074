// Comparing and describing Eigen build configurations (see build_config.hpp).
#include "sotvsa/kernel/build_config.hpp"

namespace sotvsa {

bool eigen_compatible(const BuildConfig& a, const BuildConfig& b) {
  return a.eigen_version == b.eigen_version && a.max_align_bytes == b.max_align_bytes &&
         a.max_static_align_bytes == b.max_static_align_bytes &&
         a.malloc_already_aligned == b.malloc_already_aligned && a.index_bytes == b.index_bytes;
}

std::string describe(const BuildConfig& c) {
  const int v = c.eigen_version;
  return "Eigen " + std::to_string(v / 10000) + "." + std::to_string(v / 100 % 100) + "." + std::to_string(v % 100) +
         ", heap alignment " + std::to_string(c.max_align_bytes) + " B, fixed-size alignment " +
         std::to_string(c.max_static_align_bytes) + " B, blocks " +
         (c.malloc_already_aligned ? "from malloc" : "by Eigen's own aligned scheme") + ", " +
         std::to_string(c.index_bytes) + "-byte indices, vectorization " + (c.vectorization ? c.vectorization : "?") +
         ", sanitizer " + (c.sanitizer ? c.sanitizer : "?");
}

}  // namespace sotvsa
