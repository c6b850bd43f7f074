// Fuzz target: a URDF document given to the loader (load_urdf_string), with a fixed and
// with a free-flyer root (the input's length picks one).
//
// A document is either loaded into a model whose kinematics can be evaluated at the
// neutral configuration, or refused with a std::exception that says why; anything else
// (a crash, ASan/UBSan, an exception with no message) is a finding.
#include "dynamics/math/configuration.hpp"
#include "dynamics/math/data.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/urdf.hpp"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

using namespace sotvsa::dynamics;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > (1u << 16)) return 0;
  const std::string xml(reinterpret_cast<const char*>(data), size);
  const RootJoint root = size % 2 == 0 ? RootJoint::fixed : RootJoint::free_flyer;
  try {
    const Model model = load_urdf_string(xml, root, "<fuzz>");
    Data d(model);
    forward_kinematics(model, d, neutral(model));
    update_frame_placements(model, d);
  } catch (const std::exception& e) {
    if (!e.what() || !*e.what()) {
      std::fprintf(stderr, "fuzz_urdf: refused with an empty message\n");
      std::abort();
    }
  }
  return 0;
}
