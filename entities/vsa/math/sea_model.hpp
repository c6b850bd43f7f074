// A plain series-elastic actuator: one linear spring, tau = k x1, K = k. x2 has no effect
// (a fixed-stiffness actuator seen through the same interface); its limits are infinite
// so the MPC puts no barrier on it and its nominal-position pull keeps it still.
// Exists to show that a new actuator is a few lines against ActuatorModel.
#pragma once

#include "vsa/math/actuator_model.hpp"

#include <array>
#include <limits>

namespace sotvsa::vsa {

class SeaModel final : public ActuatorModel {
 public:
  SeaModel() {
    limits_.x1_min = -0.3;
    limits_.x1_max = 0.3;
    limits_.x2_min = -std::numeric_limits<double>::infinity();
    limits_.x2_max = std::numeric_limits<double>::infinity();
  }

  std::string_view name() const override { return "SEA"; }

  void evaluate(double x1, double /*x2*/, SpringMaps& m, MapOrder /*order*/) const override {
    m.torque = k_ * x1;
    m.stiffness = k_;
    m.torque_gradient << k_, 0.0;
    m.stiffness_gradient.setZero();
    m.torque_hessian.setZero();
    m.stiffness_hessian.setZero();
  }

 protected:
  std::span<const ParameterInfo> model_parameter_info() const override { return kInfo; }
  double* model_parameter(int index) override { return index == 0 ? &k_ : nullptr; }

 private:
  static constexpr std::array<ParameterInfo, 1> kInfo{{{"k", "spring stiffness [N m/rad]"}}};
  double k_ = 300.0;
};

}  // namespace sotvsa::vsa
