// The CoM kept viable as acceleration bounds over a horizon (docs/hqp.md sec. 6.14): the
// horizontal accelerations c''_x, c''_y a stage may ask so that, held for `horizon` h, the
// linear inverted pendulum's capture point still lies inside the support box less a margin.
//
// One idea: with the CoP p bounded to [lo, hi] (per axis) the LIP's viability kernel is
// xi = c + c'/omega in [lo, hi] (xi' = omega (xi - p): inside, p = xi holds it; outside, no
// CoP in the box turns it back). So bound the capture point the held acceleration a leads to:
//   xi_h = c + h c' + h^2/2 a + (c' + h a) / omega,   lo + margin <= xi_h <= hi - margin,
// linear in a with slope K = h^2/2 + h/omega > 0:
//   (lo' - xi0_h) / K <= a <= (hi' - xi0_h) / K,   xi0_h = c + (h + 1/omega) c'.
// The ends never cross (lo' <= hi', K > 0). A state already past saving on one side (even
// the CoP at the far edge, a = omega^2 (c - hi), leaves xi_h beyond hi') is told that
// fastest return, a <= omega^2 (c - hi), and nothing on the other side (one-sided): never
// more than a CoP in the box gives; where the stage's cones cannot give it either, its
// level yields (the least violation: the hardest brake they allow) and the stage says so.
//   ComViabilityBounds b;  b.omega = std::sqrt(9.81 / 0.8);  b.horizon = 1e-3;  b.margin = 0.01;
//   b.support_min = {-0.1, -0.13};  b.support_max = {0.13, 0.13};     // world x, y [m]
//   ComViability out;  b.compute(c, c_dot, out);                     // out.lower, out.upper
// Allocates nothing; the caller validates the parameters (validate()).
#pragma once

#include <Eigen/Core>

namespace sotvsa::sot {

struct ComViability {
  Eigen::Vector2d lower = Eigen::Vector2d::Zero();  // bounds on c''_x, c''_y [m/s^2] (-inf: dropped)
  Eigen::Vector2d upper = Eigen::Vector2d::Zero();  // (+inf: dropped)
  Eigen::Vector2d capture_point = Eigen::Vector2d::Zero();  // xi = c + c'/omega now (x, y)
  bool viable = true;  // both axes can keep xi_h inside with a CoP in the box
};

struct ComViabilityBounds {
  double omega = 3.5;     // sqrt(g / z) [1/s]
  double horizon = 1e-3;  // h: how long the asked acceleration is taken to be held [s], > 0
  double margin = 0.0;    // the capture point's box inside the support, on every side [m], >= 0
  Eigen::Vector2d support_min = Eigen::Vector2d::Constant(-0.1);  // the CoP's box, world x, y [m]
  Eigen::Vector2d support_max = Eigen::Vector2d::Constant(0.1);

  // Throws std::invalid_argument naming the first bad value (e.g. a margin that leaves no box).
  void validate() const;
  // The bounds at CoM position c (x, y used) and velocity c_dot (x, y used). No allocation.
  void compute(const Eigen::Ref<const Eigen::VectorXd>& c, const Eigen::Ref<const Eigen::VectorXd>& c_dot,
               ComViability& out) const;
  // K = h^2/2 + h/omega: how far xi_h moves per unit of held acceleration [s^2].
  double slope() const { return 0.5 * horizon * horizon + horizon / omega; }
};


}  // namespace sotvsa::sot
