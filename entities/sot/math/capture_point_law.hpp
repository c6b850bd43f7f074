// A capture-point CoM law: the CoM task's reference acceleration from the instantaneous
// capture point, driven back inside the support (docs/hqp.md sec. 6.9).
//
// One idea: in the linear inverted pendulum (linear_inverted_pendulum.hpp) the CoP p sets
// the CoM's horizontal acceleration, c'' = omega^2 (c - p), and only the capture point
// xi = c + c'/omega diverges, xi' = omega (xi - p). So choose the CoP that makes xi converge
// to its reference at rate k,
//   p* = xi + (k / omega) (xi - xi_ref)        (then xi' = -k (xi - xi_ref)),
// clamp it into the support (a CoP outside it is one the feet cannot give), and ask the CoM
// for the acceleration that CoP gives: c''_xy = omega^2 (c - p). Unclamped this is the PD
//   c'' = -k omega (c - c_ref) - (omega + k) c'      (xi_ref = c_ref at rest),
// so it changes nothing near rest; under a push it puts the CoP on the support's edge at
// once and keeps it there while xi is outside reach, where a PD with the same stiffness
// asks for a CoP far beyond the edge (and the stage either tips the feet or gives the
// CoM task up). The height is held by a PD: c''_z = kp_z (z_ref - z) - kd_z z'.
//
// With the angular momentum's rate L' about the CoM that the stage is asked for (an
// angular-momentum task, e.g. L' = -k_L L), the CoP of the ground wrench that gives both
// c'' and L' is (moments about the CoM, f_z = m g, height z = g / omega^2)
//   p_x = c_x - c''_x / omega^2 - L'_y / (m g),   p_y = c_y - c''_y / omega^2 + L'_x / (m g),
// so the law asks c''_x = omega^2 (c_x - p_x) - L'_y / (m z), c''_y = omega^2 (c_y - p_y) +
// L'_x / (m z): the CoP stays where the law puts it while the momentum is damped (the
// centroidal moment pivot, p + L' / (m g), is what moves the capture point; damping the
// momentum a push at the waist injected moves it further out, and brakes the CoM more).
//
//   CapturePointLaw law;
//   law.omega = std::sqrt(9.81 / 0.8); law.gain = 10;
//   law.support_min = {-0.1, -0.16}; law.support_max = {0.13, 0.16};   // world x, y [m]
//   CapturePointCommand out;
//   capture_point_com_acceleration(law, c, c_dot, c_ref, out);         // out.ddc: 3
//   law.mass = 58; capture_point_com_acceleration(law, c, c_dot, c_ref, out, L_dot_ref);
// Allocates nothing; the caller validates the parameters (validate()).
#pragma once

#include <Eigen/Core>

namespace sotvsa::sot {

struct CapturePointLaw {
  double omega = 3.5;   // sqrt(g / z) [1/s]
  double gain = 10.0;   // k: the capture point's convergence rate while the CoP is inside [1/s]
  Eigen::Vector2d support_min = Eigen::Vector2d::Constant(-0.1);  // the CoP's box, world x, y [m]
  Eigen::Vector2d support_max = Eigen::Vector2d::Constant(0.1);
  double kp_z = 100.0;  // the height's PD [1/s^2], [1/s]
  double kd_z = 20.0;
  double mass = 0.0;     // m [kg], for the angular momentum's term (0: the term is off)
  double gravity = 9.81;  // g [m/s^2]

  // Throws std::invalid_argument naming the first bad value (configuration time).
  void validate() const;
};

struct CapturePointCommand {
  Eigen::Vector3d ddc = Eigen::Vector3d::Zero();  // the CoM's reference acceleration
  Eigen::Vector2d capture_point = Eigen::Vector2d::Zero();  // xi (x, y)
  Eigen::Vector2d cop = Eigen::Vector2d::Zero();  // the CoP it asks for, inside the box
  bool saturated = false;                         // p* was outside the box (clamped)
};

// The law at CoM position c, velocity c_dot and reference c_ref (at rest: xi_ref = c_ref's
// x, y; z_ref = its z), all world [m], [m/s]; L_dot_ref: the angular momentum's rate about
// the CoM asked of the stage (world, N m), used when law.mass > 0.
void capture_point_com_acceleration(const CapturePointLaw& law, const Eigen::Vector3d& c, const Eigen::Vector3d& c_dot,
                                    const Eigen::Vector3d& c_ref, CapturePointCommand& out,
                                    const Eigen::Vector3d& L_dot_ref = Eigen::Vector3d::Zero());

}  // namespace sotvsa::sot
