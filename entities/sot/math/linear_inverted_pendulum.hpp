// The linear inverted pendulum (LIP) and its capture point: the reference model a push
// sweep is judged against (docs/hqp.md sec. 6.8).
//
// One idea: along one horizontal axis, a point mass m at constant height z with its
// centre of pressure p and an external force F follows
//   c'' = omega^2 (c - p) + F / m,   omega = sqrt(g / z),
// and its capture point xi = c + c' / omega obeys the first-order
//   xi' = omega (xi - p) + F / (m omega).
// Only xi diverges (c follows xi stably), so the pendulum can still stop without a step
// iff xi can be brought over a CoP inside the support: iff xi ends a push inside it.
//
// The push bound. Start at rest at distance d from the support's edge (the side the push
// goes to), hold the CoP at that edge from the onset (the most any CoP can resist), and
// push with a constant F for T seconds. With x = xi - p_edge, x(0) = -d:
//   x(t) = e^{omega t} (-d + F (1 - e^{-omega t}) / (m omega^2)),   0 <= t <= T,
// increasing in t for F > 0, and after the push x' = omega x keeps its sign. So the push is
// survived iff x(T) <= 0, and the largest force is
//   F_max = m g d / (z (1 - e^{-omega T})).
// (As T -> 0, F_max T -> m omega d: the impulse that puts xi on the edge; as T -> inf,
// F_max -> m g d / z: the static lean.) tests/sot/test_linear_inverted_pendulum.cpp checks
// it against a numerical integration of the pendulum.
//
//   LinearInvertedPendulum lip{58.0, 0.80};               // mass [kg], CoM height [m]
//   double f = lip_push_bound(lip, 0.16, 0.1);            // d = 0.16 m, a 0.1 s push [N]
#pragma once

namespace sotvsa::sot {

struct LinearInvertedPendulum {
  double mass = 0.0;        // m [kg]
  double com_height = 0.0;  // z, above the ground [m]
  double gravity = 9.81;    // g [m/s^2]
  double omega() const;     // sqrt(g / z) [1/s]
};

// xi = c + c' / omega (one axis).
double capture_point(double c, double c_dot, double omega);

// The capture point, relative to a CoP held fixed at p, after a constant force `force` for
// `duration` s, starting at xi0 - p (closed form above).
double capture_point_after_push(const LinearInvertedPendulum& lip, double xi0_minus_p, double force,
                                double duration);

// The largest constant force over `duration` s that a pendulum at rest `edge_distance`
// from the support's edge survives with its CoP at that edge from the onset (the push
// toward that edge). Throws std::invalid_argument naming the bad value when a parameter
// is not positive (edge_distance may be 0: the bound is 0).
double lip_push_bound(const LinearInvertedPendulum& lip, double edge_distance, double duration);

}  // namespace sotvsa::sot
