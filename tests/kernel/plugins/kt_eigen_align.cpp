// Built with -DEIGEN_MAX_ALIGN_BYTES=128 (see CMakeLists.txt): a plugin whose Eigen heap
// blocks are aligned, and so allocated and freed, differently from the kernel's. It
// registers nothing: the loader must refuse it before calling its registration.
#include "sotvsa/kernel/plugin.hpp"

#include <cstdlib>

SOTVSA_PLUGIN("kt_eigen_align", "test plugin built with another Eigen alignment than the kernel") {
  std::abort();  // reaching this means the Eigen configuration check let it through
}
