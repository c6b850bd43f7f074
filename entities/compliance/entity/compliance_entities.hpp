// Registration functions of the compliance plugin.
#pragma once

#include "sotvsa/kernel/factory.hpp"

namespace sotvsa::compliance {
void register_compliance_solver(EntityFactory& factory);
}  // namespace sotvsa::compliance
