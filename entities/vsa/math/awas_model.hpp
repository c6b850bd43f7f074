// AwAS (Jafari, Tsagarakis, Caldwell, T-Mech 2013): two antagonistic springs of constant
// k slide along a lever at distance r; motor 1 sets the lever angle, motor 2 sets r.
//
//   tau = k r^2 sin(2 phi),   K = d tau / d phi = 2 k r^2 cos(2 phi),   phi = x1, r = x2.
//
// Nearly linear in phi at small deflection (the paper's "LQR-like" actuator). Parameters
// sized for an HRP-2 hip (docs/actuators.md): k = 1e5 N/m, phi in +-0.25 rad,
// r in [0.02, 0.10] m.
#pragma once

#include "vsa/math/actuator_model.hpp"

namespace sotvsa::vsa {

class AwasModel final : public ActuatorModel {
 public:
  AwasModel();

  std::string_view name() const override { return "AwAS"; }
  void evaluate(double x1, double x2, SpringMaps& maps, MapOrder order) const override;

  double spring_constant() const { return k_; }

 protected:
  std::span<const ParameterInfo> model_parameter_info() const override;
  double* model_parameter(int index) override;
  void check_parameters() const override;

 private:
  double k_ = 1e5;  // each spring [N/m]
};

}  // namespace sotvsa::vsa
