// Built with -DSOTVSA_KERNEL_ABI=999 (see CMakeLists.txt): a plugin for another kernel.
// It registers nothing: the loader must refuse it before calling its registration.
#include "sotvsa/kernel/plugin.hpp"

#include <cstdlib>

SOTVSA_PLUGIN("kt_badabi", "test plugin built against a kernel ABI that does not exist") {
  std::abort();  // reaching this means the ABI check let it through
}
