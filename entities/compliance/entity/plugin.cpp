#include "compliance_entities.hpp"

#include "sotvsa/kernel/plugin.hpp"

SOTVSA_PLUGIN("compliance", "operational-space inverse compliance: ComplianceSolver (joint compliances and "
                            "stiffnesses from task compliance references, paper sec. II-C)") {
  sotvsa::compliance::register_compliance_solver(factory);
}
