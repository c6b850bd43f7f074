// The build settings that decide whether Eigen objects can cross between the kernel and a
// plugin.
//
// Values hold Eigen vectors and matrices that one side allocates and the other frees or
// reads, so both must agree on how Eigen lays out and allocates them: the heap alignment
// (EIGEN_MAX_ALIGN_BYTES, 16 by default, 32 with -mavx, 64 with -mavx512f), the alignment
// of fixed-size members (EIGEN_MAX_STATIC_ALIGN_BYTES: struct layout), the allocation
// scheme (EIGEN_MALLOC_ALREADY_ALIGNED: plain malloc, or Eigen's own blocks that keep the
// malloc'd pointer in front, which GCC's -fsanitize=address and a larger alignment select),
// the index type and Eigen's version. The instruction sets and the sanitizer are recorded to
// explain a mismatch, not compared: they matter only through the settings above.
//
// `this_build_config` is evaluated where it is used (constexpr: internal linkage), so the
// kernel's plugin loader and each plugin's SOTVSA_PLUGIN record their own compiler's view.
#pragma once

#include <Eigen/Core>

#include <string>

namespace sotvsa {

struct BuildConfig {
  int eigen_version;           // 30400 for Eigen 3.4.0
  int max_align_bytes;         // EIGEN_MAX_ALIGN_BYTES: heap blocks of dynamic-size objects
  int max_static_align_bytes;  // EIGEN_MAX_STATIC_ALIGN_BYTES: fixed-size members (layout)
  int malloc_already_aligned;  // 1: blocks from malloc, freed by free; 0: Eigen's own scheme
  int index_bytes;             // sizeof(Eigen::Index)
  const char* vectorization;   // instruction sets Eigen uses (informative)
  const char* sanitizer;       // "address", "thread" or "none" (informative)
};

// Whether Eigen objects allocated on one side can be used and freed on the other.
bool eigen_compatible(const BuildConfig& a, const BuildConfig& b);
// One line, e.g. "Eigen 3.4.0, heap alignment 16 B, fixed-size alignment 16 B, blocks
// from malloc, 8-byte indices, vectorization SSE2, sanitizer none".
std::string describe(const BuildConfig& c);

// Internal linkage (constexpr, not inline), like this_build_config below.
namespace build_config_detail {
#if defined(EIGEN_VECTORIZE_AVX512)
constexpr const char* kVectorization = "AVX-512";
#elif defined(EIGEN_VECTORIZE_AVX2)
constexpr const char* kVectorization = "AVX2";
#elif defined(EIGEN_VECTORIZE_AVX)
constexpr const char* kVectorization = "AVX";
#elif defined(EIGEN_VECTORIZE_SSE4_2)
constexpr const char* kVectorization = "SSE4.2";
#elif defined(EIGEN_VECTORIZE_SSE2)
constexpr const char* kVectorization = "SSE2";
#elif defined(EIGEN_VECTORIZE)
constexpr const char* kVectorization = "yes (not x86)";
#else
constexpr const char* kVectorization = "none";
#endif

#if defined(__SANITIZE_ADDRESS__)
constexpr const char* kSanitizer = "address";
#elif defined(__SANITIZE_THREAD__)
constexpr const char* kSanitizer = "thread";
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr const char* kSanitizer = "address";
#elif __has_feature(thread_sanitizer)
constexpr const char* kSanitizer = "thread";
#else
constexpr const char* kSanitizer = "none";
#endif
#else
constexpr const char* kSanitizer = "none";
#endif
}  // namespace build_config_detail

// Not inline: each translation unit (the loader, each plugin) has its own copy, computed
// with its own flags.
constexpr BuildConfig this_build_config{
    EIGEN_WORLD_VERSION * 10000 + EIGEN_MAJOR_VERSION * 100 + EIGEN_MINOR_VERSION,
    EIGEN_MAX_ALIGN_BYTES,
    EIGEN_MAX_STATIC_ALIGN_BYTES,
    EIGEN_MALLOC_ALREADY_ALIGNED,
    static_cast<int>(sizeof(Eigen::Index)),
    build_config_detail::kVectorization,
    build_config_detail::kSanitizer};

}  // namespace sotvsa
