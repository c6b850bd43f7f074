// JointLimitBounds: the acceleration bounds that keep the actuated joints inside their
// position limits (sot::JointLimitBounds, math/joint_limit_bounds.hpp), as a task given
// as bounds for the constrained SotTorqueSolver: J selects the joints' accelerations,
// lower <= J qdd + drift <= upper. The actuated joints are taken to be the last na
// coordinates of q and of v, one each (a free-flying robot with 1-dof joints: HRP-2).
//
//   jl = new("JointLimitBounds", "joint_limits", {dt = 1e-3})
//   jl.q_min = ...; jl.q_max = ...        -- na values each (e.g. from RobotDynamics:position_limits)
//   jl.a_max = {40}                       -- the braking each joint can count on (1 or na values)
//   plug(robot.q, jl.q); plug(robot.v, jl.v)
//   sot:add_inequality("joint_limits", na)  -- added before the tasks it must rank above
//   plug(jl.J, sot.joint_limits_J); plug(jl.drift, sot.joint_limits_drift)
//   plug(jl.lower, sot.joint_limits_lower); plug(jl.upper, sot.joint_limits_upper)
#include "sot_entities.hpp"

#include "sot/math/joint_limit_bounds.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <cmath>

namespace sotvsa::sot {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

class JointLimitBoundsEntity final : public Entity {
public:
  JointLimitBoundsEntity(Graph& g, std::string name)
      : Entity(g, std::move(name), "JointLimitBounds",
               "acceleration bounds that keep the actuated joints inside their position limits") {
    add_parameter("q_min", bounds_.q_min, "the joints' lower limits (na values) [rad]",
                  [this](const VectorXd& v) { check_limits(v, "q_min"); }, [this] { resize(); });
    add_parameter("q_max", bounds_.q_max, "the joints' upper limits (na values, as many as q_min) [rad]",
                  [this](const VectorXd& v) { check_limits(v, "q_max"); }, [this] { resize(); });
    add_parameter("a_max", a_max_, "the braking acceleration each joint can count on: 1 value or na, > 0 [rad/s^2]",
                  [this](const VectorXd& v) {
                    if (v.size() == 0 || !(v.array() > 0).all() || !v.allFinite())
                      throw Error("a_max must be 1 or na finite values > 0", this->name() + ".a_max",
                                  "give the deceleration the actuators reach, e.g. {40}");
                  },
                  [this] { resize(); });
    add_parameter("dt", bounds_.dt, "how long the stage holds an acceleration: its period [s]",
                  [this](const double& v) {
                    if (!(v > 0) || !std::isfinite(v))
                      throw Error("dt must be > 0", this->name() + ".dt", "give the whole-body stage's period, e.g. 1e-3");
                  });
    resize();
  }

private:
  Eigen::Index na() const { return bounds_.q_min.size(); }
  void check_limits(const VectorXd& v, const char* which) const {
    for (Eigen::Index j = 0; j < v.size(); ++j) {
      if (std::isnan(v[j]))
        throw Error(std::string(which) + "[" + std::to_string(j + 1) + "] is NaN", name() + "." + which,
                    "give a limit, or +-inf for none");
    }
  }
  void resize() {
    const Eigen::Index n = na();
    if (bounds_.q_max.size() != n) return;  // checked again when an input is read
    bounds_.a_max = a_max_.size() == 1 ? VectorXd::Constant(n, a_max_[0]) : a_max_;
    lower_value_.resize(n);
    upper_value_.resize(n);
  }
  void evaluate(Tick t) {
    const VectorXd& q = q_(t);
    const VectorXd& v = v_(t);
    const Eigen::Index n = na();
    if (bounds_.q_max.size() != n || bounds_.a_max.size() != n)
      throw Error("q_min has " + std::to_string(n) + " values, q_max " + std::to_string(bounds_.q_max.size()) +
                      ", a_max " + std::to_string(a_max_.size()),
                  name() + " at tick " + std::to_string(t), "give q_min and q_max na values each, a_max 1 or na");
    if (q.size() < n || v.size() < n)
      throw Error(name() + ".q has " + std::to_string(q.size()) + " and .v " + std::to_string(v.size()) +
                      " values, fewer than the " + std::to_string(n) + " joints",
                  name() + " at tick " + std::to_string(t), "plug the robot's q and v (the joints last)");
    bounds_.compute(q.tail(n), v.tail(n), lower_value_, upper_value_);
  }

  JointLimitBounds bounds_;
  VectorXd a_max_ = VectorXd::Constant(1, 40.0);
  VectorXd lower_value_, upper_value_;

  Input<VectorXd>& q_ = add_input<VectorXd>("q", "robot configuration (nq; the na joints last)");
  Input<VectorXd>& v_ = add_input<VectorXd>("v", "robot velocity (nv; the na joints last)");
  Output<std::int64_t>& eval_ = add_shared_computation("evaluate", "computes lower and upper (count)",
                                                        [this](Tick t) { evaluate(t); });
  Output<MatrixXd>& J_ = add_output<MatrixXd>("J", "na x nv: the joints' accelerations out of qdd",
                                              [this](MatrixXd& out, Tick t) {
                                                const Eigen::Index n = na(), nv = v_(t).size();
                                                if (out.rows() != n || out.cols() != nv) {
                                                  out.setZero(n, nv);
                                                  out.rightCols(n).setIdentity();
                                                }
                                              });
  Output<VectorXd>& drift_ = add_output<VectorXd>("drift", "na zeros (a selection has no drift)",
                                                  [this](VectorXd& out, Tick) { out.setZero(na()); });
  Output<VectorXd>& lower_ =
      add_output_of(eval_, "lower", "the smallest acceleration of each joint [rad/s^2]", lower_value_);
  Output<VectorXd>& upper_ =
      add_output_of(eval_, "upper", "the largest acceleration of each joint [rad/s^2]", upper_value_);
};

}  // namespace

void register_joint_limit_bounds(EntityFactory& factory) {
  factory.add<JointLimitBoundsEntity>("JointLimitBounds",
                                      "acceleration bounds that keep the joints inside their position limits");
}

}  // namespace sotvsa::sot
