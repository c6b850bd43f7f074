#include "vsa/math/vsa_problem.hpp"

#include "vsa/math/barrier.hpp"

#include <cmath>
#include <limits>

namespace sotvsa::vsa {

template class DdpSolver<VsaProblem>;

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
  return b;
}

void VsaProblem::set_weights(const VsaCostWeights& w) {
  weights_ = w;
  rollout_order_ = w.gauss_newton ? MapOrder::kGradient : MapOrder::kHessian;
  update_margins();
}

void VsaProblem::set_bounds(const VsaBounds& bounds) {
  bounds_ = bounds;
  update_margins();
}

void VsaProblem::update_margins() {
  // The margins come from the model's ranges, not from the (possibly relaxed) bounds of
  // one solve, so that relaxing a bound moves the barrier without reshaping it.
  const VsaBounds nominal = bounds_from_model();
  for (int i = 0; i < 4; ++i) {
    state_eps_[i] = margin(nominal.state_min[i], nominal.state_max[i], weights_.barrier_margin);
    state_free_min_[i] = bounds_.state_min[i] + state_eps_[i];
    state_free_max_[i] = bounds_.state_max[i] - state_eps_[i];
  }
  for (int i = 0; i < 2; ++i) {
    control_eps_[i] = margin(nominal.control_min[i], nominal.control_max[i], weights_.accel_barrier_margin);
    control_free_min_[i] = bounds_.control_min[i] + control_eps_[i];
    control_free_max_[i] = bounds_.control_max[i] - control_eps_[i];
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

double VsaProblem::state_cost(int t, const State& x, KnotData& d, double w_tau, double w_k) const {
  double barrier = 0.0;
  for (int i = 0; i < 4; ++i) {
    if (x[i] > state_free_min_[i] && x[i] < state_free_max_[i]) continue;
    barrier += box_barrier(x[i], bounds_.state_min[i], bounds_.state_max[i], state_eps_[i]).value;
  }
  if (!(barrier < kInf)) return kInf;  // also catches NaN
  model_->evaluate(x[0], x[1], d.maps, rollout_order_);
  const double e_tau = d.maps.torque - torque_ref(t);
  const double dx2 = x[1] - nominal_x2_;
  double cost = w_tau * e_tau * e_tau + weights_.velocity[0] * x[2] * x[2] +
                weights_.velocity[1] * x[3] * x[3] + weights_.nominal_x2 * dx2 * dx2 +
                weights_.barrier * barrier;
  if (w_k != 0.0) {
    const double e_k = d.maps.stiffness - stiffness_ref_;
    cost += w_k * e_k * e_k;
  }
  if (weights_.torque_rate != 0.0) {
    const double e_rate = d.maps.torque_gradient.dot(x.tail<2>()) - torque_ref_rate();
    cost += weights_.torque_rate * e_rate * e_rate;
  }
  return cost;
}

void VsaProblem::state_derivatives(int t, const State& x, const KnotData& d, double w_tau, double w_k,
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
    if (x[i] > state_free_min_[i] && x[i] < state_free_max_[i]) continue;
    const BarrierValue b = box_barrier(x[i], bounds_.state_min[i], bounds_.state_max[i], state_eps_[i]);
    out.lx[i] += weights_.barrier * b.first;
    out.lxx(i, i) += weights_.barrier * b.second;
  }
}

double VsaProblem::running_cost(int t, const State& x, const Control& u, KnotData& d) const {
  double cost = state_cost(t, x, d, weights_.torque, weights_.stiffness);
  if (!(cost < kInf)) return kInf;
  double barrier = 0.0;
  for (int j = 0; j < 2; ++j) {
    if (u[j] > control_free_min_[j] && u[j] < control_free_max_[j]) continue;
    barrier += box_barrier(u[j], bounds_.control_min[j], bounds_.control_max[j], control_eps_[j]).value;
  }
  cost += weights_.control[0] * u[0] * u[0] + weights_.control[1] * u[1] * u[1] + weights_.barrier * barrier;
  return cost < kInf ? cost : kInf;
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
    if (u[j] > control_free_min_[j] && u[j] < control_free_max_[j]) continue;
    const BarrierValue b = box_barrier(u[j], bounds_.control_min[j], bounds_.control_max[j], control_eps_[j]);
    out.lu[j] += weights_.barrier * b.first;
    out.luu(j, j) += weights_.barrier * b.second;
  }
  out.lux.setZero();
}

double VsaProblem::terminal_cost(const State& x, KnotData& d) const {
  return state_cost(terminal_index_, x, d, weights_.terminal_torque, weights_.terminal_stiffness);
}

void VsaProblem::terminal_cost_derivatives(const State& x, const KnotData& d,
                                           CostDerivatives<nx, nu>& out) const {
  state_derivatives(terminal_index_, x, d, weights_.terminal_torque, weights_.terminal_stiffness, out);
}

}  // namespace sotvsa::vsa
