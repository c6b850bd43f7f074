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
  }
  for (int i = 0; i < 2; ++i) {
    control_eps_[i] = margin(nominal.control_min[i], nominal.control_max[i], weights_.accel_barrier_margin);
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
    barrier += box_barrier(x[i], bounds_.state_min[i], bounds_.state_max[i], state_eps_[i]).value;
  }
  if (!(barrier < kInf)) return kInf;  // also catches NaN
  model_->evaluate(x[0], x[1], d.maps, rollout_order_);
  const double e_tau = d.maps.torque - torque_ref(t);
  const double e_k = d.maps.stiffness - stiffness_ref_;
  const double dx2 = x[1] - nominal_x2_;
  return w_tau * e_tau * e_tau + w_k * e_k * e_k + weights_.velocity[0] * x[2] * x[2] +
         weights_.velocity[1] * x[3] * x[3] + weights_.nominal_x2 * dx2 * dx2 +
         weights_.barrier * barrier;
}

void VsaProblem::state_derivatives(int t, const State& x, const KnotData& d, double w_tau, double w_k,
                                   CostDerivatives<nx, nu>& out) const {
  const SpringMaps& m = d.maps;
  const double e_tau = m.torque - torque_ref(t);
  const double e_k = m.stiffness - stiffness_ref_;
  out.lx.head<2>() = (2.0 * w_tau * e_tau) * m.torque_gradient;
  out.lxx.topLeftCorner<2, 2>().noalias() = (2.0 * w_tau) * m.torque_gradient * m.torque_gradient.transpose();
  if (w_k != 0.0) {
    out.lx.head<2>() += (2.0 * w_k * e_k) * m.stiffness_gradient;
    out.lxx.topLeftCorner<2, 2>().noalias() +=
        (2.0 * w_k) * m.stiffness_gradient * m.stiffness_gradient.transpose();
  }
  if (!weights_.gauss_newton) {
    out.lxx.topLeftCorner<2, 2>() += (2.0 * w_tau * e_tau) * m.torque_hessian + (2.0 * w_k * e_k) * m.stiffness_hessian;
  }
  out.lxx.topRightCorner<2, 2>().setZero();
  out.lxx.bottomLeftCorner<2, 2>().setZero();
  out.lxx.bottomRightCorner<2, 2>().setZero();
  out.lx[1] += 2.0 * weights_.nominal_x2 * (x[1] - nominal_x2_);
  out.lxx(1, 1) += 2.0 * weights_.nominal_x2;
  out.lx.tail<2>() = 2.0 * weights_.velocity.cwiseProduct(x.tail<2>());
  out.lxx(2, 2) += 2.0 * weights_.velocity[0];
  out.lxx(3, 3) += 2.0 * weights_.velocity[1];
  for (int i = 0; i < 4; ++i) {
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
    barrier += box_barrier(u[j], bounds_.control_min[j], bounds_.control_max[j], control_eps_[j]).value;
  }
  cost += weights_.control[0] * u[0] * u[0] + weights_.control[1] * u[1] * u[1] + weights_.barrier * barrier;
  return cost < kInf ? cost : kInf;
}

void VsaProblem::running_cost_derivatives(int t, const State& x, const Control& u, const KnotData& d,
                                          CostDerivatives<nx, nu>& out) const {
  state_derivatives(t, x, d, weights_.torque, weights_.stiffness, out);
  out.lu = 2.0 * weights_.control.cwiseProduct(u);
  out.luu.setZero();
  out.luu.diagonal() = 2.0 * weights_.control;
  for (int j = 0; j < 2; ++j) {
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
