// Shared test fixtures: the two robots every property is checked on (the project's
// HRP-2-sized humanoid and iCub, both in the repository: iCub is tests/dynamics/models/,
// with its licence), and random states.
#pragma once

#include <memory>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "dynamics/math/configuration.hpp"
#include "dynamics/math/data.hpp"
#include "dynamics/math/model.hpp"
#include "dynamics/math/urdf.hpp"

namespace sotvsa::dynamics::test {

inline std::string humanoid_path() { return SOTVSA_SOURCE_DIR "/scripts/models/hrp2_vsa.urdf"; }
inline std::string icub_path() { return SOTVSA_SOURCE_DIR "/tests/dynamics/models/icub.urdf"; }

inline std::string robot_path(const std::string& robot) {
  return robot == "icub" ? icub_path() : humanoid_path();
}

// A test run on each robot (parameter "hrp2_vsa" or "icub"), with a free flyer.
class RobotTest : public ::testing::TestWithParam<std::string> {
protected:
  void SetUp() override {
    const std::string path = robot_path(GetParam());
    UrdfOptions options;
    options.root = root_joint();
    options.warn = [](const std::string&) {};  // iCub's placeholder warning: tested in urdf
    model = std::make_unique<Model>(load_urdf(path, options));
    data = std::make_unique<Data>(*model);
    q = Eigen::VectorXd(model->nq);
    v = Eigen::VectorXd(model->nv);
    a = Eigen::VectorXd(model->nv);
  }
  virtual RootJoint root_joint() const { return RootJoint::free_flyer; }

  // A random state: q within limits, v and a of the given scales.
  void randomize(double v_scale = 1.0, double a_scale = 1.0) {
    random_configuration(*model, rng, q);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < model->nv; ++k) {
      v[k] = v_scale * u(rng);
      a[k] = a_scale * u(rng);
    }
  }

  std::unique_ptr<Model> model;
  std::unique_ptr<Data> data;
  Eigen::VectorXd q, v, a;
  std::mt19937 rng{12345};
};

#define SOTVSA_ON_ROBOTS(fixture)                                                   \
  INSTANTIATE_TEST_SUITE_P(Robots, fixture, ::testing::Values("hrp2_vsa", "icub"), \
                           [](const auto& param_info) { return param_info.param; })

}  // namespace sotvsa::dynamics::test
