#include "vsa/math/vsa_problem.hpp"

#include "vsa/math/barrier.hpp"

#include <cmath>
#include <limits>

namespace sotvsa::vsa {

template class DdpSolver<VsaProblem>;

// The knot functions below are called 25 times per rollout and per backward pass; the
// small helpers are forced inline into them (g++ would otherwise call each separately).

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double margin(double lo, double hi, double fraction) {
  // eps for a finite range; an infinite range has no barrier, eps is unused.
  return (std::isfinite(lo) && std::isfinite(hi)) ? fraction * (hi - lo) : 1.0;
}
}  // namespace

VsaProblem::VsaProblem(const ActuatorModel& model, double dt) : model_(&model), dt_(dt) {
  bounds_ = bounds_from_model();
  nominal_x2_ = 0.5 * (model.limits().x2_min + model.limits().x2_max);
  if (!std::isfinite(nominal_x2_)) nominal_x2_ = 0.0;
  update_margins();
}

VsaBounds VsaProblem::bounds_from_model() const {
  const ActuatorLimits& l = model_->limits();
  VsaBounds b;
  b.state_min << l.x1_min, l.x2_min, -l.x1_rate_max, -l.x2_rate_max;
  b.state_max << l.x1_max, l.x2_max, l.x1_rate_max, l.x2_rate_max;
  b.control_min << -l.x1_accel_max, -l.x2_accel_max;
  b.control_max << l.x1_accel_max, l.x2_accel_max;
  b.stop_min << l.x1_min, l.x2_min;
  b.stop_max << l.x1_max, l.x2_max;
  return b;
}

void VsaProblem::set_weights(const VsaCostWeights& w) {
  weights_ = w;
  rollout_order_ = w.gauss_newton ? MapOrder::kGradient : MapOrder::kHessian;
  refresh_nominal();  // the margin fractions may have changed
  update_margins();
}

void VsaProblem::set_bounds(const VsaBounds& bounds) {
  bounds_ = bounds;
  update_margins();
}

void VsaProblem::refresh_nominal() {
  // The margins come from the model's ranges, not from the (possibly relaxed) bounds of
  // one solve, so that relaxing a bound moves the barrier without reshaping it.
  nominal_ = bounds_from_model();
  nominal_revision_ = model_->revision();
  const VsaBounds& nominal = nominal_;
  for (int i = 0; i < 4; ++i) {
    margins_.state_eps[i] = margin(nominal.state_min[i], nominal.state_max[i], weights_.barrier_margin);
  }
  for (int i = 0; i < 2; ++i) {
    margins_.control_eps[i] = margin(nominal.control_min[i], nominal.control_max[i], weights_.accel_barrier_margin);
    // Braking at the edge of the acceleration barrier's free zone: the plan must be able
    // to stop without even touching that barrier, which leaves the rest of the
    // acceleration range (0.4 a_max by default) to absorb what the prediction misses
    // (the link's motion, the one-tick-late feed-forward).
    braking_accel_[i] = std::isfinite(nominal.control_max[i]) ? nominal.control_max[i] - margins_.control_eps[i] : 0.0;
    fallback_accel_[i] = std::isfinite(nominal.control_max[i]) ? 0.95 * nominal.control_max[i] : 0.0;
    // The acceleration barrier's smooth part, over the model's acceleration range.
    const double lo = nominal.control_min[i], hi = nominal.control_max[i];
    const bool finite = std::isfinite(lo) && std::isfinite(hi) && hi > lo;
    margins_.control_mid[i] = finite ? 0.5 * (lo + hi) : 0.0;
    margins_.control_inv_half[i] = finite ? 2.0 / (hi - lo) : 0.0;
    margins_.control_smooth[i] = finite ? weights_.accel_barrier_curvature[i] : 0.0;
  }
}

void VsaProblem::update_margins() {
  // Per tick (set_bounds): only the free zones follow the bounds.
  if (model_->revision() != nominal_revision_) refresh_nominal();
  for (int i = 0; i < 4; ++i) {
    margins_.state_free_min[i] = bounds_.state_min[i] + margins_.state_eps[i];
    margins_.state_free_max[i] = bounds_.state_max[i] - margins_.state_eps[i];
  }
  for (int i = 0; i < 2; ++i) {
    margins_.control_free_min[i] = bounds_.control_min[i] + margins_.control_eps[i];
    margins_.control_free_max[i] = bounds_.control_max[i] - margins_.control_eps[i];
  }
}

void VsaProblem::dynamics_derivatives(int, const State&, const Control&, StateMatrix& fx,
                                      InputMatrix& fu) const {
  fx.setIdentity();
  fx.topRightCorner<2, 2>() = dt_ * Eigen::Matrix2d::Identity();
  fu.setZero();
  fu.topRows<2>() = (0.5 * dt_ * dt_) * Eigen::Matrix2d::Identity();
  fu.bottomRows<2>() = dt_ * Eigen::Matrix2d::Identity();
}

[[gnu::always_inline]] inline double VsaProblem::state_barrier(const State& x) const {
  double barrier = 0.0;
  for (int i = 0; i < 4; ++i) {
    if (x[i] > margins_.state_free_min[i] && x[i] < margins_.state_free_max[i]) continue;
    barrier += box_barrier(x[i], bounds_.state_min[i], bounds_.state_max[i], margins_.state_eps[i]).value;
  }
  return barrier;
}

[[gnu::always_inline]] inline double VsaProblem::state_cost(int t, const State& x, KnotData& d, double w_tau, double w_k) const {
  const double barrier = state_barrier(x);
  if (!(barrier < kInf)) return kInf;  // also catches NaN
  model_->evaluate(x[0], x[1], d.maps, rollout_order_);
  return state_cost_from_maps(t, x, d.maps, barrier, w_tau, w_k);
}

[[gnu::always_inline]] inline double VsaProblem::state_cost_from_maps(int t, const State& x, const SpringMaps& m, double barrier, double w_tau,
                                        double w_k) const {
  const double e_tau = m.torque - torque_ref(t);
  const double dx2 = x[1] - nominal_x2_;
  double cost = w_tau * e_tau * e_tau + weights_.velocity[0] * x[2] * x[2] +
                weights_.velocity[1] * x[3] * x[3] + weights_.nominal_x2 * dx2 * dx2 +
                weights_.barrier * barrier;
  if (w_k != 0.0) {
    const double e_k = m.stiffness - stiffness_ref_;
    cost += w_k * e_k * e_k;
  }
  if (weights_.torque_rate != 0.0) {
    const double e_rate = m.torque_gradient.dot(x.tail<2>()) - torque_ref_rate();
    cost += weights_.torque_rate * e_rate * e_rate;
  }
  return cost;
}

[[gnu::always_inline]] inline void VsaProblem::state_derivatives(int t, const State& x, const KnotData& d, double w_tau, double w_k,
                                   CostDerivatives<nx, nu>& out) const {
  const SpringMaps& m = d.maps;
  const double g_tau = 2.0 * w_tau * (m.torque - torque_ref(t));
  const double gx1 = m.torque_gradient[0], gx2 = m.torque_gradient[1];
  // Gauss-Newton: 2 w grad tau grad tau^T (+ the same for K).
  double h11 = 2.0 * w_tau * gx1 * gx1, h12 = 2.0 * w_tau * gx1 * gx2, h22 = 2.0 * w_tau * gx2 * gx2;
  out.lx[0] = g_tau * gx1;
  out.lx[1] = g_tau * gx2 + 2.0 * weights_.nominal_x2 * (x[1] - nominal_x2_);
  out.lx[2] = 2.0 * weights_.velocity[0] * x[2];
  out.lx[3] = 2.0 * weights_.velocity[1] * x[3];
  double g_k = 0.0;
  if (w_k != 0.0) {
    g_k = 2.0 * w_k * (m.stiffness - stiffness_ref_);
    const double kx1 = m.stiffness_gradient[0], kx2 = m.stiffness_gradient[1];
    out.lx[0] += g_k * kx1;
    out.lx[1] += g_k * kx2;
    h11 += 2.0 * w_k * kx1 * kx1;
    h12 += 2.0 * w_k * kx1 * kx2;
    h22 += 2.0 * w_k * kx2 * kx2;
  }
  if (!weights_.gauss_newton) {
    h11 += g_tau * m.torque_hessian(0, 0) + g_k * m.stiffness_hessian(0, 0);
    h12 += g_tau * m.torque_hessian(0, 1) + g_k * m.stiffness_hessian(0, 1);
    h22 += g_tau * m.torque_hessian(1, 1) + g_k * m.stiffness_hessian(1, 1);
  }
  out.lxx.setZero();
  out.lxx(0, 0) = h11;
  out.lxx(0, 1) = h12;
  out.lxx(1, 0) = h12;
  out.lxx(1, 1) = h22 + 2.0 * weights_.nominal_x2;
  out.lxx(2, 2) = 2.0 * weights_.velocity[0];
  out.lxx(3, 3) = 2.0 * weights_.velocity[1];
  if (weights_.torque_rate != 0.0) {
    const double w = weights_.torque_rate;
    const double e_rate = gx1 * x[2] + gx2 * x[3] - torque_ref_rate();
    out.lx[2] += 2.0 * w * e_rate * gx1;
    out.lx[3] += 2.0 * w * e_rate * gx2;
    out.lxx(2, 2) += 2.0 * w * gx1 * gx1;
    out.lxx(2, 3) += 2.0 * w * gx1 * gx2;
    out.lxx(3, 2) += 2.0 * w * gx1 * gx2;
    out.lxx(3, 3) += 2.0 * w * gx2 * gx2;
  }
  for (int i = 0; i < 4; ++i) {
    if (x[i] > margins_.state_free_min[i] && x[i] < margins_.state_free_max[i]) continue;
    const BarrierValue b = box_barrier(x[i], bounds_.state_min[i], bounds_.state_max[i], margins_.state_eps[i]);
    out.lx[i] += weights_.barrier * b.first;
    out.lxx(i, i) += weights_.barrier * b.second;
  }
}

[[gnu::always_inline]] inline double VsaProblem::control_cost(const Control& u) const {
  double barrier = 0.0;
  // The smooth parts first, then the C^2 barriers: the lockstep kernel's order.
  for (int j = 0; j < 2; ++j) {
    if (margins_.control_smooth[j] == 0.0) continue;
    barrier += smooth_barrier_part(u[j], margins_.control_mid[j], margins_.control_inv_half[j],
                                   margins_.control_smooth[j]).value;
  }
  for (int j = 0; j < 2; ++j) {
    if (u[j] > margins_.control_free_min[j] && u[j] < margins_.control_free_max[j]) continue;
    barrier += box_barrier(u[j], bounds_.control_min[j], bounds_.control_max[j], margins_.control_eps[j]).value;
  }
  return weights_.control[0] * u[0] * u[0] + weights_.control[1] * u[1] * u[1] + weights_.barrier * barrier;
}

double VsaProblem::running_cost(int t, const State& x, const Control& u, KnotData& d) const {
  const double cost = state_cost(t, x, d, weights_.torque, weights_.stiffness);
  if (!(cost < kInf)) return kInf;
  const double total = cost + control_cost(u);
  return total < kInf ? total : kInf;
}

double VsaProblem::running_cost_from_data(int t, const State& x, const Control& u, const KnotData& d) const {
  const double barrier = state_barrier(x);
  if (!(barrier < kInf)) return kInf;
  const double total = state_cost_from_maps(t, x, d.maps, barrier, weights_.torque, weights_.stiffness) + control_cost(u);
  return total < kInf ? total : kInf;
}

void VsaProblem::running_cost_derivatives(int t, const State& x, const Control& u, const KnotData& d,
                                          CostDerivatives<nx, nu>& out) const {
  state_derivatives(t, x, d, weights_.torque, weights_.stiffness, out);
  out.lu[0] = 2.0 * weights_.control[0] * u[0];
  out.lu[1] = 2.0 * weights_.control[1] * u[1];
  out.luu(0, 0) = 2.0 * weights_.control[0];
  out.luu(0, 1) = 0.0;
  out.luu(1, 0) = 0.0;
  out.luu(1, 1) = 2.0 * weights_.control[1];
  for (int j = 0; j < 2; ++j) {
    if (margins_.control_smooth[j] == 0.0) continue;
    const BarrierValue s = smooth_barrier_part(u[j], margins_.control_mid[j], margins_.control_inv_half[j],
                                               margins_.control_smooth[j]);
    out.lu[j] += weights_.barrier * s.first;
    out.luu(j, j) += weights_.barrier * s.second;
  }
  for (int j = 0; j < 2; ++j) {
    if (u[j] > margins_.control_free_min[j] && u[j] < margins_.control_free_max[j]) continue;
    const BarrierValue b = box_barrier(u[j], bounds_.control_min[j], bounds_.control_max[j], margins_.control_eps[j]);
    out.lu[j] += weights_.barrier * b.first;
    out.luu(j, j) += weights_.barrier * b.second;
  }
  out.lux.setZero();
}

double VsaProblem::braking_barrier(const State& x, Eigen::Vector4d* gradient, Eigen::Matrix4d* hessian) const {
  double total = 0.0;
  for (int i = 0; i < 2; ++i) {
    const double a = braking_accel_[i];
    if (!(a > 0.0)) continue;
    const double v = x[2 + i];
    const double v_up = v > 0.0 ? v : 0.0, v_down = v < 0.0 ? -v : 0.0;
    // Where the coordinate stops if braked now at `a`, moving up or down.
    const double stop_up = x[i] + v_up * v_up / (2.0 * a);
    const double stop_down = x[i] - v_down * v_down / (2.0 * a);
    for (int side = 0; side < 2; ++side) {
      const bool up = side == 0;
      const double stop = up ? stop_up : stop_down;
      if (up ? stop < bounds_.stop_max[i] - margins_.state_eps[i] : stop > bounds_.stop_min[i] + margins_.state_eps[i]) continue;
      const double bound = up ? bounds_.stop_max[i] : bounds_.stop_min[i];
      if (!std::isfinite(bound)) continue;
      const BarrierValue b = barrier_of_distance(up ? bound - stop : stop - bound, margins_.state_eps[i]);
      total += b.value;
      if (gradient == nullptr || !std::isfinite(b.value)) continue;
      // d stop / d (x_i, v_i) = (1, |v| / a) on the moving side; Gauss-Newton Hessian.
      const double slope = up ? -b.first : b.first;  // d b / d stop
      const double jv = (up ? v_up : -v_down) / a;
      (*gradient)[i] += slope;
      (*gradient)[2 + i] += slope * jv;
      (*hessian)(i, i) += b.second;
      (*hessian)(i, 2 + i) += b.second * jv;
      (*hessian)(2 + i, i) += b.second * jv;
      (*hessian)(2 + i, 2 + i) += b.second * jv * jv;
    }
  }
  return total;
}

double VsaProblem::terminal_cost_from_data(const State& x, const KnotData& d) const {
  const double barrier = state_barrier(x);
  if (!(barrier < kInf)) return kInf;
  const double cost =
      state_cost_from_maps(terminal_index_, x, d.maps, barrier, weights_.terminal_torque, weights_.terminal_stiffness);
  const double braking = braking_barrier(x, nullptr, nullptr);
  return braking < kInf ? cost + weights_.barrier * braking : kInf;
}

double VsaProblem::terminal_cost(const State& x, KnotData& d) const {
  const double cost = state_cost(terminal_index_, x, d, weights_.terminal_torque, weights_.terminal_stiffness);
  if (!(cost < kInf)) return kInf;
  const double braking = braking_barrier(x, nullptr, nullptr);
  return braking < kInf ? cost + weights_.barrier * braking : kInf;
}

void VsaProblem::terminal_cost_derivatives(const State& x, const KnotData& d,
                                           CostDerivatives<nx, nu>& out) const {
  state_derivatives(terminal_index_, x, d, weights_.terminal_torque, weights_.terminal_stiffness, out);
  Eigen::Vector4d g = Eigen::Vector4d::Zero();
  Eigen::Matrix4d h = Eigen::Matrix4d::Zero();
  braking_barrier(x, &g, &h);
  out.lx += weights_.barrier * g;
  out.lxx += weights_.barrier * h;
}

}  // namespace sotvsa::vsa
