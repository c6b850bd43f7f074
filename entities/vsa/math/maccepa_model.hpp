// MACCEPA (Van Ham, Vanderborght et al., RAS 2007): a lever of length B on the equilibrium
// motor, a pin on the link at distance C > B, a spring k between them whose pretension P
// is set by a cable on motor 2.
//
//   L(a) = sqrt(B^2 + C^2 - 2 B C cos a),   beta = P - (C - B),
//   tau  = k B C sin a (1 + beta / L),      K = d tau / d a,      a = x1, P = x2.
//
// Clearly nonlinear in the deflection (the paper's test of the DDP on a hard cost
// landscape), linear in P. The derivatives are written through w(a) = sin(a) / L(a):
// tau = k B C (sin a + beta w), so every derivative is a derivative of w.
// Parameters sized for an HRP-2 knee (docs/actuators.md): k = 2e4 N/m, B = 0.08 m,
// C = 0.25 m, a in +-0.6 rad, P in [0, 0.2] m.
#pragma once

#include "vsa/math/actuator_model.hpp"

namespace sotvsa::vsa {

class MaccepaModel final : public ActuatorModel {
 public:
  MaccepaModel();

  std::string_view name() const override { return "MACCEPA"; }
  void evaluate(double x1, double x2, SpringMaps& maps, MapOrder order) const override;

  double spring_constant() const { return k_; }
  double lever_length() const { return b_; }
  double pin_distance() const { return c_; }

 protected:
  std::span<const ParameterInfo> model_parameter_info() const override;
  double* model_parameter(int index) override;
  void check_parameters() const override;

 private:
  double k_ = 2e4;   // spring [N/m]
  double b_ = 0.08;  // lever length B [m]
  double c_ = 0.25;  // pin distance C [m]
};

}  // namespace sotvsa::vsa
