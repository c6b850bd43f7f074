// The tests that every one of the paper's actuators must pass, run for each: a suite
// derived from BothActuators gets the actuator of its parameter (0 AwAS, 1 MACCEPA) from
// actuator(), and is instantiated with SOTVSA_FOR_BOTH_ACTUATORS (tests named .../AwAS,
// .../MACCEPA).
#pragma once

#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"

#include <gtest/gtest.h>

#include <string>

namespace sotvsa::vsa::test {

class BothActuators : public ::testing::TestWithParam<int> {
 protected:
  const ActuatorModel& actuator() const {
    return GetParam() == 0 ? static_cast<const ActuatorModel&>(awas_) : maccepa_;
  }

 private:
  AwasModel awas_;
  MaccepaModel maccepa_;
};

inline std::string actuator_test_name(const ::testing::TestParamInfo<int>& info) {
  return info.param == 0 ? "AwAS" : "MACCEPA";
}

}  // namespace sotvsa::vsa::test

#define SOTVSA_FOR_BOTH_ACTUATORS(suite)                                                 \
  INSTANTIATE_TEST_SUITE_P(BothActuators, suite, ::testing::Values(0, 1),                \
                           ::sotvsa::vsa::test::actuator_test_name)
