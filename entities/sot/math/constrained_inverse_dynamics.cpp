#include "sot/math/constrained_inverse_dynamics.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace sotvsa::sot {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double box_distance(double v, double lo, double up) { return v < lo ? lo - v : (v > up ? v - up : 0.0); }
}  // namespace

void wrench_cone(const SoleGeometry& g, WrenchCone& U) {
  const double X = 0.5 * g.length, Y = 0.5 * g.width, mu = g.friction;
  U.setZero();
  U(0, 2) = 1.0;  // f_z >= f_min
  // friction: f_x <= mu f_z, -f_x <= mu f_z, the same along y
  U.row(1) << -1, 0, mu, 0, 0, 0;
  U.row(2) << 1, 0, mu, 0, 0, 0;
  U.row(3) << 0, -1, mu, 0, 0, 0;
  U.row(4) << 0, 1, mu, 0, 0, 0;
  // centre of pressure (p_x, p_y) = (-n_y, n_x) / f_z
  if (g.cop_region == CopRegion::diamond) {
    // the corner forces of a rigid foot on 4 equal springs, f_z/4 (1 + s_x p_x/X + s_y p_y/Y)
    // at corner (s_x X, s_y Y): all >= 0 iff |p_x|/X + |p_y|/Y <= 1 (docs/hqp.md sec. 6.13)
    int r = 5;
    for (int sx = 1; sx >= -1; sx -= 2)    // front, back
      for (int sy = 1; sy >= -1; sy -= 2)  // left, right
        U.row(r++) << 0, 0, 0.25, 0.25 * sy / Y, -0.25 * sx / X, 0;
  } else {  // inside [-X, X] x [-Y, Y]
    U.row(5) << 0, 0, Y, -1, 0, 0;  // p_y <= Y
    U.row(6) << 0, 0, Y, 1, 0, 0;   // p_y >= -Y
    U.row(7) << 0, 0, X, 0, 1, 0;   // p_x <= X
    U.row(8) << 0, 0, X, 0, -1, 0;  // p_x >= -X
  }
  // yaw: n_z <= mu (X + Y) f_z - |Y f_x + mu n_x| - |X f_y + mu n_y| (rows 9-12) and
  //      n_z >= -mu (X + Y) f_z + |Y f_x - mu n_x| + |X f_y - mu n_y| (rows 13-16)
  int r = 9;
  for (int s1 = 1; s1 >= -1; s1 -= 2)
    for (int s2 = 1; s2 >= -1; s2 -= 2) {
      U.row(r) << -s1 * Y, -s2 * X, mu * (X + Y), -s1 * mu, -s2 * mu, -1;
      U.row(r + 4) << -s1 * Y, -s2 * X, mu * (X + Y), s1 * mu, s2 * mu, 1;
      ++r;
    }
}

const char* wrench_cone_row_name(int r, CopRegion region) {
  static const char* names[kWrenchConeRows] = {
      "unilateral", "friction_x+", "friction_x-", "friction_y+", "friction_y-", "cop_y+",
      "cop_y-",     "cop_x+",      "cop_x-",      "yaw_max",     "yaw_max",     "yaw_max",
      "yaw_max",    "yaw_min",     "yaw_min",     "yaw_min",     "yaw_min"};
  static const char* corners[4] = {"corner_front_left", "corner_front_right", "corner_back_left", "corner_back_right"};
  if (region == CopRegion::diamond && r >= 5 && r <= 8) return corners[r - 5];
  return r >= 0 && r < kWrenchConeRows ? names[r] : "?";
}

double corner_force_floor(const SoleGeometry& g) {
  if (g.cop_region != CopRegion::diamond) return 0.0;
  return std::max(0.0, std::min(g.min_corner_force, 0.25 * g.max_normal_force));
}

void sole_wrench_map(const SoleGeometry& g, const Eigen::Matrix3d& R, Eigen::Matrix<double, 6, 6>& T) {
  // f_c = R' f, n_c = R' n - c x (R' f): the moment about the rectangle's centre c
  Eigen::Matrix3d C;
  C << 0, 0, g.center_y, 0, 0, -g.center_x, -g.center_y, g.center_x, 0;
  T.setZero();
  T.topLeftCorner<3, 3>() = R.transpose();
  T.bottomRightCorner<3, 3>() = R.transpose();
  T.bottomLeftCorner<3, 3>().noalias() = -C * R.transpose();
}

std::vector<int> ConstrainedInverseDynamics::level_rows(int nv, int na, int soles, const std::vector<int>& task_rows) {
  if (nv < 1 || na < 1 || na > nv)
    throw std::invalid_argument("ConstrainedInverseDynamics: need 1 <= na <= nv, got nv = " + std::to_string(nv) +
                                ", na = " + std::to_string(na));
  if (soles < 0) throw std::invalid_argument("ConstrainedInverseDynamics: soles must be >= 0");
  std::vector<int> rows;
  const int dynamics = (nv - na) + 6 * soles;
  if (dynamics > 0) rows.push_back(dynamics);
  rows.push_back(kWrenchConeRows * soles + na);
  rows.push_back(na);  // the torque rate
  for (std::size_t i = 0; i < task_rows.size(); ++i) {
    if (task_rows[i] < 1)
      throw std::invalid_argument("ConstrainedInverseDynamics: task " + std::to_string(i) + " needs >= 1 row, got " +
                                  std::to_string(task_rows[i]));
    rows.push_back(task_rows[i]);
  }
  rows.push_back(na);  // the regularisation (tau = 0; w = 0 uses the same count: see below)
  return rows;
}

ConstrainedInverseDynamics::ConstrainedInverseDynamics(int nv, int na, int soles, const std::vector<int>& task_rows,
                                                       Regularisation regularisation, HqpSettings settings)
    : nv_(nv),
      na_(na),
      nw_(6 * soles),
      regularisation_(regularisation),
      problem_(nv + 6 * soles, [&] {
        std::vector<int> rows = level_rows(nv, na, soles, task_rows);
        if (regularisation == Regularisation::wrench) rows.back() = soles > 0 ? 6 * soles : na;
        if (regularisation == Regularisation::torque_and_moments) rows.back() = na + 3 * soles;
        return rows;
      }()),
      ws_(problem_, settings),
      exact_warm_(ws_),
      rate_warm_(ws_) {
  dynamics_level_ = (nv - na) + 6 * soles > 0 ? 0 : -1;
  bounds_level_ = dynamics_level_ + 1;
  rate_level_ = bounds_level_ + 1;
  first_task_level_ = rate_level_ + 1;
  regularisation_level_ = first_task_level_ + static_cast<int>(task_rows.size());
  if (regularisation_ != Regularisation::torque && soles == 0) regularisation_ = Regularisation::torque;
  soles_.resize(static_cast<std::size_t>(soles));
  for (auto& s : soles_) {
    s.J.setZero(6, nv);
    s.drift.setZero(6);
  }
  for (int m : task_rows) {
    BoundedTask t;
    t.J.setZero(m, nv);
    t.drift.setZero(m);
    t.lower.setZero(m);
    t.upper.setZero(m);
    tasks_.push_back(std::move(t));
    held_ddx_.emplace_back(Eigen::VectorXd::Zero(m));
    held_residual_.push_back(0.0);
  }
  tau_lower_.setConstant(na, -kInf);
  tau_upper_.setConstant(na, kInf);
  tau_step_.setConstant(na, kInf);
  tau_prev_.setZero(na);
  exact_tau_.setZero(na);
  previous_active_.assign(static_cast<std::size_t>(soles), 1);
  previous_active_set_.assign(ws_.active_set.size(), HqpRowState::free);
  tau_.setZero(na);
  tau_try_.setZero(na);
  qdd_.setZero(nv);
  w_.setZero(nw_);
  if (dynamics_level_ >= 0) problem_.level(dynamics_level_).hard = true;
  problem_.level(bounds_level_).hard = true;
  if (regularisation_ == Regularisation::wrench) {
    HqpLevel& R = problem_.level(regularisation_level_);
    R.A.setZero();
    R.A.rightCols(nw_).setIdentity();
    R.lower.setZero();
    R.upper.setZero();
  }
}

// The rows of every level from M, b, the soles and the tasks (docs/hqp.md sec. 6.1).
void ConstrainedInverseDynamics::fill(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                      const Eigen::Ref<const Eigen::VectorXd>& b) {
  const int nb = nv_ - na_, S = soles();
  if (dynamics_level_ >= 0) {
    HqpLevel& L = problem_.level(dynamics_level_);
    if (nb > 0) {  // A_u qdd - J_u' w = -b_u
      L.A.topLeftCorner(nb, nv_) = A.topRows(nb);
      for (int s = 0; s < S; ++s)
        L.A.block(0, nv_ + 6 * s, nb, 6) = -soles_[static_cast<std::size_t>(s)].J.leftCols(nb).transpose();
      L.lower.head(nb) = -b.head(nb);
      L.upper.head(nb) = L.lower.head(nb);
    }
    for (int s = 0; s < S; ++s) {
      const ConstrainedSole& sole = soles_[static_cast<std::size_t>(s)];
      const int r = nb + 6 * s;
      auto rows = L.A.middleRows(r, 6);
      if (sole.active) {  // J_s qdd = -a_s
        rows.leftCols(nv_) = sole.J;
        rows.block(0, nv_ + 6 * s, 6, 6).setZero();
        L.lower.segment<6>(r) = -sole.drift;
      } else {  // released: w_s = 0
        rows.leftCols(nv_).setZero();
        rows.block(0, nv_ + 6 * s, 6, 6).setIdentity();
        L.lower.segment<6>(r).setZero();
      }
      L.upper.segment<6>(r) = L.lower.segment<6>(r);
    }
  }
  {
    HqpLevel& L = problem_.level(bounds_level_);
    for (int s = 0; s < S; ++s) {
      const ConstrainedSole& sole = soles_[static_cast<std::size_t>(s)];
      const int r = kWrenchConeRows * s;
      if (sole.active) {
        wrench_cone(sole.geometry, U_);
        sole_wrench_map(sole.geometry, sole.R, T_);
        L.A.block<kWrenchConeRows, 6>(r, nv_ + 6 * s).noalias() = U_ * T_;
        L.lower.segment<kWrenchConeRows>(r).setZero();
        L.upper.segment<kWrenchConeRows>(r).setConstant(kInf);
        L.upper(r) = sole.geometry.max_normal_force;
        L.lower(r) = std::min(sole.geometry.min_normal_force, sole.geometry.max_normal_force);
        L.lower.segment<4>(r + 5).setConstant(corner_force_floor(sole.geometry));  // 0 but for the diamond
      } else {
        L.A.block<kWrenchConeRows, 6>(r, nv_ + 6 * s).setZero();
        L.lower.segment<kWrenchConeRows>(r).setConstant(-kInf);
        L.upper.segment<kWrenchConeRows>(r).setConstant(kInf);
      }
    }
    const int r = kWrenchConeRows * S;  // tau_lower - b_a <= A_a qdd - J_a' w <= tau_upper - b_a
    L.A.block(r, 0, na_, nv_) = A.bottomRows(na_);
    for (int s = 0; s < S; ++s)
      L.A.block(r, nv_ + 6 * s, na_, 6) = -soles_[static_cast<std::size_t>(s)].J.rightCols(na_).transpose();
    L.lower.segment(r, na_) = tau_lower_ - b.tail(na_);
    L.upper.segment(r, na_) = tau_upper_ - b.tail(na_);
  }
  {  // the torque rate's rows (their bounds: set_rate_bounds)
    HqpLevel& L = problem_.level(rate_level_);
    L.A.leftCols(nv_) = A.bottomRows(na_);
    for (int s = 0; s < S; ++s) L.A.middleCols(nv_ + 6 * s, 6) = -soles_[static_cast<std::size_t>(s)].J.rightCols(na_).transpose();
  }
  for (int i = 0; i < tasks(); ++i) {
    const BoundedTask& t = tasks_[static_cast<std::size_t>(i)];
    HqpLevel& L = problem_.level(first_task_level_ + i);
    if (t.active) {
      L.A.leftCols(nv_) = t.J;
      L.lower = t.lower - t.drift;
      L.upper = t.upper - t.drift;
    } else {
      L.A.leftCols(nv_).setZero();
      L.lower.setConstant(-kInf);
      L.upper.setConstant(kInf);
    }
  }
  if (regularisation_ != Regularisation::wrench) {  // tau = 0
    HqpLevel& L = problem_.level(regularisation_level_);
    auto tau_rows = L.A.topRows(na_);
    tau_rows.leftCols(nv_) = A.bottomRows(na_);
    for (int s = 0; s < S; ++s)
      tau_rows.block(0, nv_ + 6 * s, na_, 6) = -soles_[static_cast<std::size_t>(s)].J.rightCols(na_).transpose();
    L.lower.head(na_) = -b.tail(na_);
    if (regularisation_ == Regularisation::torque_and_moments)
      for (int s = 0; s < S; ++s) {  // moment_weight n_c = 0: the moments at the rectangle's centre, sole axes
        const ConstrainedSole& sole = soles_[static_cast<std::size_t>(s)];
        auto rows = L.A.middleRows(na_ + 3 * s, 3);
        rows.setZero();
        if (sole.active) {
          sole_wrench_map(sole.geometry, sole.R, T_);
          rows.block<3, 6>(0, nv_ + 6 * s) = moment_weight_ * T_.bottomRows<3>();
        }
        L.lower.segment<3>(na_ + 3 * s).setZero();
      }
    L.upper = L.lower;
  }
}

// tau_prev - step - b_a <= A_a qdd - J_a' w <= tau_prev + step - b_a, or free (+-inf). With
// toward (the exact optimum's torque, on_change), each joint's box is also kept between
// tau_prev and toward: a joint the exact optimum does not move stays where it is, so the
// tasks cannot take the freedom the bound joints leave out on the others (measured: without
// it the CoM and momentum tasks swing the arms and chest at their bound, docs/hqp.md 6.14).
void ConstrainedInverseDynamics::set_rate_bounds(bool bounded, const Eigen::Ref<const Eigen::VectorXd>& b,
                                                 const Eigen::VectorXd* toward) {
  HqpLevel& L = problem_.level(rate_level_);
  const int nb = nv_ - na_;
  for (int j = 0; j < na_; ++j) {
    const bool on = bounded && std::isfinite(tau_step_(j));
    double lo = tau_(j) - tau_step_(j), up = tau_(j) + tau_step_(j);
    if (on && toward) {
      lo = std::max(lo, std::min(tau_(j), (*toward)(j)));
      up = std::min(up, std::max(tau_(j), (*toward)(j)));
      // a box narrower than a micro-N m is the point it is about: an equality, not two
      // bounds a rounding apart (which the levels below would hold only to the tolerance)
      if (up - lo < 1e-6) lo = up = tau_(j);
    }
    L.lower(j) = on ? lo - b(nb + j) : -kInf;
    L.upper(j) = on ? up - b(nb + j) : kInf;
  }
}

// tau = A_a qdd + b_a - J_a' w of the workspace's x, into tau_try_ (false: not finite).
bool ConstrainedInverseDynamics::torque_of_solution(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                                    const Eigen::Ref<const Eigen::VectorXd>& b) {
  const Eigen::VectorXd& x = ws_.x;
  tau_try_.noalias() = A.bottomRows(na_) * x.head(nv_);
  tau_try_ += b.tail(na_);
  for (int s = 0; s < soles(); ++s)
    tau_try_.noalias() -= soles_[static_cast<std::size_t>(s)].J.rightCols(na_).transpose() * x.segment<6>(nv_ + 6 * s);
  return tau_try_.allFinite();
}

// Which soles were switched since the last solve: released (the optimum jumps: the
// take-off's 40 N m) or landed on. A landing is not a trigger of the rate level, nor the
// active-set change it makes (its cone's rows enter): the impact needs its torque at once
// (rate-limited there, the measured landing tipped a sole: docs/hqp.md sec. 6.14).
void ConstrainedInverseDynamics::sole_switches(bool& released, bool& landed) {
  released = landed = false;
  std::size_t k = 0;
  for (const auto& s : soles_) {
    released = released || (previous_active_[k] && !s.active);
    landed = landed || (!previous_active_[k] && s.active);
    previous_active_[k++] = static_cast<char>(s.active);
  }
}

// Where a cold solve starts: no acceleration, the weight shared by the active soles, each
// pushing along its normal at the rectangle's centre, strictly inside every cone row (from
// x = 0, the cones' apex, every row is tight and the active set is built one row per step).
// m from the free flyer's linear block of A (m I); gravity along -z.
void ConstrainedInverseDynamics::set_cold_start(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  Eigen::VectorXd& x0 = ws_.cold_start;
  x0.setZero();
  int active = 0;
  for (const auto& s : soles_) active += s.active ? 1 : 0;
  if (nv_ - na_ < 3 || active == 0) return;
  const double weight = 9.81 * A.topLeftCorner<3, 3>().trace() / 3.0;
  for (int k = 0; k < soles(); ++k) {
    const ConstrainedSole& s = soles_[static_cast<std::size_t>(k)];
    if (!s.active) continue;
    // inside [f_min, f_max]: at the middle of a bound below the share (0 when f_max = 0)
    double fz = std::max({weight / active, s.geometry.min_normal_force, 8.0 * corner_force_floor(s.geometry)});
    if (fz > s.geometry.max_normal_force) fz = 0.5 * (std::min(s.geometry.min_normal_force, s.geometry.max_normal_force) +
                                                      s.geometry.max_normal_force);
    const Eigen::Vector3d f(0.0, 0.0, fz);
    const Eigen::Vector3d c(s.geometry.center_x, s.geometry.center_y, 0.0);
    x0.segment<3>(nv_ + 6 * k).noalias() = s.R * f;
    x0.segment<3>(nv_ + 6 * k + 3).noalias() = s.R * c.cross(f);
  }
}

bool ConstrainedInverseDynamics::finite_inputs(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                               const Eigen::Ref<const Eigen::VectorXd>& b) const {
  if (A.rows() != nv_ || A.cols() != nv_ || b.size() != nv_) return false;
  if (tau_lower_.size() != na_ || tau_upper_.size() != na_ || tau_step_.size() != na_) return false;
  for (Eigen::Index j = 0; j < na_; ++j)
    if (!(tau_step_(j) >= 0.0)) return false;  // NaN or negative
  if (!(moment_weight_ >= 0.0) || !std::isfinite(moment_weight_)) return false;
  for (const auto& s : soles_)
    if (s.J.rows() != 6 || s.J.cols() != nv_ || s.drift.size() != 6) return false;
  for (const auto& t : tasks_) {
    const Eigen::Index m = t.J.rows();
    if (t.J.cols() != nv_ || t.drift.size() != m || t.lower.size() != m || t.upper.size() != m) return false;
  }
  return true;
}

bool ConstrainedInverseDynamics::solve(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                       const Eigen::Ref<const Eigen::VectorXd>& b) {
  bool sizes = finite_inputs(A, b);
  for (int i = 0; sizes && i < tasks(); ++i) sizes = tasks_[static_cast<std::size_t>(i)].J.rows() == problem_.rows(first_task_level_ + i);
  if (!sizes) {
    ws_.status = HqpStatus::invalid_input;
    ws_.failed_level = -1;
    return false;
  }
  fill(A, b);
  set_cold_start(A);
  bool released = false, landed = false;
  sole_switches(released, landed);
  const bool previous = have_previous_tau_ && !std::isinf(tau_step_.minCoeff());
  // always: one solve with the rate level bounded. on_change: the exact optimum first; the
  // rate level is bounded (a second solve) from a tick where its active set changed (not
  // by a landing) or a sole was released until the exact optimum is within one step again
  // (docs/hqp.md sec. 6.14).
  const bool always = rate_trigger_ == RateTrigger::always;
  set_rate_bounds(always && previous, b);
  if (ws_holds_rate_) {  // the exact solve starts from the last exact one, not from the bounded one
    if (ws_.has_warm_start() && !always) {
      rate_warm_.save(ws_);
      exact_warm_.restore(ws_);
    } else {  // after a reset() both are cold; under always, one solve from its own last one
      rate_warm_.clear();
      exact_warm_.clear();
    }
    ws_holds_rate_ = false;
  }
  HqpStatus st = solve_hqp(problem_, ws_);
  first_solve_iterations_ = ws_.iterations;
  if (st == HqpStatus::invalid_input || st == HqpStatus::numerical_failure) return false;
  active_set_changed_ = have_previous_tau_ &&
                        !std::equal(ws_.active_set.begin(), ws_.active_set.end(), previous_active_set_.begin());
  std::copy(ws_.active_set.begin(), ws_.active_set.end(), previous_active_set_.begin());  // same size: no allocation
  if (!torque_of_solution(A, b)) {
    ws_.status = HqpStatus::numerical_failure;
    return false;
  }
  rate_bounded_ = always && previous;
  if (!always) {
    const bool was_engaged = rate_engaged_;
    rate_engaged_ = previous && (rate_engaged_ || (active_set_changed_ && !landed) || released);
    bool within = true;  // (within the feasibility tolerance: the last bounded step ends on the bound)
    const double feas = ws_.settings.feasibility_tolerance;
    for (int j = 0; rate_engaged_ && j < na_; ++j)
      within = within && std::abs(tau_try_(j) - tau_(j)) <= tau_step_(j) + feas;
    if (rate_engaged_ && within) rate_engaged_ = false;  // the exact optimum is one step away: it is the torque
    if (rate_engaged_) {
      exact_tau_ = tau_try_;
      set_rate_bounds(true, b, toward_exact_ ? &exact_tau_ : nullptr);
      // from the last bounded solve while the level stays engaged, else from the exact one
      exact_warm_.save(ws_);
      if (was_engaged) rate_warm_.restore(ws_);
      ws_holds_rate_ = true;
      st = solve_hqp(problem_, ws_);
      if (st == HqpStatus::invalid_input || st == HqpStatus::numerical_failure) return false;
      if (!torque_of_solution(A, b)) {
        ws_.status = HqpStatus::numerical_failure;
        return false;
      }
      rate_bounded_ = true;
    }
  }
  const Eigen::VectorXd& x = ws_.x;
  tau_prev_ = tau_;
  tau_ = tau_try_;
  have_previous_tau_ = true;
  qdd_ = x.head(nv_);
  w_ = x.tail(nw_);
  for (int i = 0; i < tasks(); ++i) {
    const BoundedTask& t = tasks_[static_cast<std::size_t>(i)];
    Eigen::VectorXd& ddx = held_ddx_[static_cast<std::size_t>(i)];
    ddx.noalias() = t.J * qdd_;
    ddx += t.drift;
    double r2 = 0.0;
    for (Eigen::Index k = 0; k < ddx.size(); ++k) r2 += std::pow(box_distance(ddx(k), t.lower(k), t.upper(k)), 2);
    held_residual_[static_cast<std::size_t>(i)] = std::sqrt(r2);
  }
  return true;
}

ConstrainedInverseDynamics::LevelKind ConstrainedInverseDynamics::failed_level_kind() const {
  const int k = ws_.failed_level;
  if (k < 0 || ws_.status == HqpStatus::optimal) return LevelKind::none;
  if (k == dynamics_level_) return LevelKind::dynamics;
  if (k == bounds_level_) return LevelKind::bounds;
  if (k == rate_level_) return LevelKind::torque_rate;
  if (k == regularisation_level_) return LevelKind::regularisation;
  return LevelKind::task;
}

int ConstrainedInverseDynamics::failed_task() const {
  return failed_level_kind() == LevelKind::task ? ws_.failed_level - first_task_level_ : -1;
}

bool ConstrainedInverseDynamics::cone_active(int s, int r) const {
  return ws_.state(bounds_level_, kWrenchConeRows * s + r) != HqpRowState::free;
}

int ConstrainedInverseDynamics::torque_at_limit(int j) const {
  const HqpRowState st = ws_.state(bounds_level_, kWrenchConeRows * soles() + j);
  return st == HqpRowState::lower ? -1 : (st == HqpRowState::upper ? 1 : 0);
}

int ConstrainedInverseDynamics::torque_rate_binding(int j) const {
  const HqpLevel& L = problem_.level(rate_level_);
  if (!rate_bounded_ || !std::isfinite(L.lower(j))) return 0;
  const HqpRowState st = ws_.state(rate_level_, j);
  return st == HqpRowState::lower ? -1 : (st == HqpRowState::upper ? 1 : 0);
}

double ConstrainedInverseDynamics::torque_rate_violation() const {
  // beyond the feasibility tolerance only: a row held at its bound is off it by rounding
  if (!rate_bounded_) return 0.0;
  const double feas = ws_.settings.feasibility_tolerance;
  double sum = 0.0;
  for (int j = 0; j < na_; ++j) {
    const double beyond = std::abs(tau_(j) - tau_prev_(j)) - tau_step_(j);
    if (beyond > feas) sum += beyond * beyond;
  }
  return std::sqrt(sum);
}

int ConstrainedInverseDynamics::task_bound_active(int i, int r) const {
  const BoundedTask& t = tasks_[static_cast<std::size_t>(i)];
  if (!t.active || t.lower(r) == t.upper(r)) return 0;
  const HqpRowState st = ws_.state(first_task_level_ + i, r);
  return st == HqpRowState::lower ? -1 : (st == HqpRowState::upper ? 1 : 0);
}

}  // namespace sotvsa::sot
