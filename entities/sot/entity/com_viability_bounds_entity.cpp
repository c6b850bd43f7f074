// ComViabilityBounds: the CoM's horizontal acceleration bounds that keep the linear inverted
// pendulum's capture point inside the support box less a margin after `horizon` s
// (sot::ComViabilityBounds, math/com_viability_bounds.hpp, docs/hqp.md sec. 6.14), as a task
// given as bounds for the constrained SotTorqueSolver: J = the CoM Jacobian's x, y rows,
// lower <= J qdd + drift <= upper. Ranked above the CoM task and below the supports.
//
//   vb = new("ComViabilityBounds", "com_viability", {com_height = 0.817, horizon = 1e-3, margin = 0.02})
//   vb.support = {x_min, x_max, y_min, y_max}            -- the soles' box, world [m]
//   plug(model.com, vb.com); plug(model.Jcom, vb.Jcom); plug(model.com_drift, vb.com_drift)
//   plug(robot.v, vb.dq)
//   sot:add_inequality("com_viability", 2)                -- added before the CoM task
//   for _, s in ipairs{"J", "drift", "lower", "upper"} do plug(vb[s], sot["com_viability_" .. s]) end
// A non-finite CoM or velocity keeps the last good bounds (none before the first) and raises
// `fault`; diagnosis() names the input.
#include "sot_entities.hpp"

#include "sot/math/com_viability_bounds.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace sotvsa::sot {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

class ComViabilityBoundsEntity final : public Entity {
public:
  ComViabilityBoundsEntity(Graph& g, std::string name)
      : Entity(g, std::move(name), "ComViabilityBounds",
               "bounds on the CoM's horizontal acceleration that keep its capture point inside the support") {
    auto checked = [this](const char* pname, double& field, const char* doc, bool zero_ok) {
      add_parameter(pname, field, doc, [this, pname, zero_ok](const double& v) {
        if (!(zero_ok ? v >= 0 : v > 0) || !std::isfinite(v))
          throw Error(std::string(pname) + " is " + std::to_string(v), this->name() + "." + pname,
                      zero_ok ? "give a finite value >= 0" : "give a finite value > 0");
      }, [this] { update_bounds(); });
    };
    checked("com_height", com_height_, "the pendulum's height z above the ground: omega = sqrt(gravity / z) [m]", false);
    checked("gravity", gravity_, "g [m/s^2]", false);
    checked("horizon", bounds_.horizon, "h: how long an asked acceleration is taken to be held, >= the stage's period [s]",
            false);
    // the margin and the support are checked together before either is set: lo' <= hi'
    // holds whenever the bounds are computed (they can never cross)
    add_parameter("margin", bounds_.margin, "the capture point kept this far inside the support on every side [m]",
                  [this](const double& m) {
                    if (!(m >= 0) || !std::isfinite(m))
                      throw Error("margin is " + std::to_string(m), this->name() + ".margin", "give a finite value >= 0");
                    check_box(m, support_, "margin");
                  },
                  [this] { update_bounds(); });
    add_parameter("support", support_, "the CoP's box {x_min, x_max, y_min, y_max}, world [m] (the soles' hull)",
                  [this](const VectorXd& s) {
                    if (s.size() != 4 || !(s(0) <= s(1)) || !(s(2) <= s(3)) || !s.allFinite())
                      throw Error("support must be 4 finite values {x_min, x_max, y_min, y_max} with min <= max",
                                  this->name() + ".support", "give the soles' box, e.g. {-0.1, 0.13, -0.13, 0.13}");
                    check_box(bounds_.margin, s, "support");
                  },
                  [this] { update_bounds(); });
    add_typed_command("diagnosis", "why the last bounds were not computed (\"ok\" if they were)", [this] {
      if (!fault_value_) return std::string("ok");
      return std::string(bad_input_) + " is not finite at tick " + std::to_string(fault_tick_) +
             ": the bounds hold their last good values; check what feeds " + this->name() + "." + bad_input_;
    });
    com_drift_.set_default(VectorXd(VectorXd::Zero(3)));
    com_.set_shape({3, 1});
    const double inf = std::numeric_limits<double>::infinity();
    result_.lower.setConstant(-inf);  // no bound before the first good state
    result_.upper.setConstant(inf);
    update_bounds();
  }

private:
  void update_bounds() {
    bounds_.omega = std::sqrt(gravity_ / com_height_);
    bounds_.support_min = Eigen::Vector2d(support_(0), support_(2));
    bounds_.support_max = Eigen::Vector2d(support_(1), support_(3));
    bounds_.validate();  // the parameters' own checks make this hold
  }
  void check_box(double margin, const VectorXd& support, const char* which) const {
    for (int k = 0; k < 2; ++k) {
      if (!(support(2 * k) + margin <= support(2 * k + 1) - margin))
        throw Error("a margin of " + std::to_string(margin) + " m leaves no box along " + (k == 0 ? "x" : "y") +
                        " (support [" + std::to_string(support(2 * k)) + ", " + std::to_string(support(2 * k + 1)) + "])",
                    name() + "." + which, "give a margin below half the support's width and length");
    }
  }
  [[noreturn]] void size_error(const SignalBase& s, Eigen::Index got, const std::string& want, Tick t) const {
    throw Error(s.path() + " is " + std::to_string(got) + ", expected " + want, s.path() + " at tick " + std::to_string(t),
                "plug a signal of the expected size");
  }
  void evaluate(Tick t) {
    const VectorXd& c = com_(t);
    const MatrixXd& J = Jcom_(t);
    const VectorXd& dq = dq_(t);
    if (c.size() != 3) size_error(com_, c.size(), "3 rows", t);
    if (J.rows() != 3) size_error(Jcom_, J.rows(), "3 rows", t);
    if (dq.size() != J.cols()) size_error(dq_, dq.size(), std::to_string(J.cols()) + " rows (Jcom's columns)", t);
    Eigen::Vector3d c_dot;
    c_dot.noalias() = J * dq;  // fixed-size storage: no allocation
    bad_input_ = !c.allFinite() ? "com" : !J.allFinite() ? "Jcom" : !dq.allFinite() ? "dq" : nullptr;
    fault_value_ = bad_input_ != nullptr;
    if (fault_value_) {
      fault_tick_ = t;
      return;  // the last good bounds stay
    }
    bounds_.compute(c, c_dot, result_);
  }

  double com_height_ = 0.8, gravity_ = 9.81;
  VectorXd support_ = (VectorXd(4) << -0.1, 0.1, -0.1, 0.1).finished();
  ComViabilityBounds bounds_;
  ComViability result_;
  bool fault_value_ = false;
  const char* bad_input_ = nullptr;
  Tick fault_tick_ = 0;

  Input<VectorXd>& com_ = add_input<VectorXd>("com", "centre of mass (3), world [m]");
  Input<MatrixXd>& Jcom_ = add_input<MatrixXd>("Jcom", "3 x nv CoM Jacobian (c' = Jcom dq)");
  Input<VectorXd>& com_drift_ = add_input<VectorXd>("com_drift", "dJcom/dt dq (3; default 0)");
  Input<VectorXd>& dq_ = add_input<VectorXd>("dq", "robot velocity (nv)");
  Output<std::int64_t>& eval_ = add_shared_computation("evaluate", "computes the bounds (count)",
                                                        [this](Tick t) { evaluate(t); });
  Output<MatrixXd>& J_ = add_output<MatrixXd>("J", "2 x nv: the CoM's x, y accelerations out of qdd (Jcom's rows 1-2)",
                                              [this](MatrixXd& out, Tick t) { out = Jcom_(t).topRows(2); });
  Output<VectorXd>& drift_ = add_output<VectorXd>("drift", "the CoM drift's x, y (2)",
                                                  [this](VectorXd& out, Tick t) { out = com_drift_(t).head(2); });
  Output<VectorXd>& lower_ =
      add_output_of(eval_, "lower", "the smallest c''_x, c''_y (2) [m/s^2] (-inf: none)", result_.lower);
  Output<VectorXd>& upper_ =
      add_output_of(eval_, "upper", "the largest c''_x, c''_y (2) [m/s^2] (+inf: none)", result_.upper);
  Output<VectorXd>& capture_point_ =
      add_output_of(eval_, "capture_point", "xi = c + c'/omega (x, y) [m]", result_.capture_point);
  Output<bool>& viable_ = add_output_of(eval_, "viable",
                                        "a CoP in the box keeps the capture point inside (false: the bounds are "
                                        "one-sided, the hardest braking)",
                                        result_.viable);
  Output<bool>& fault_ = add_output_of(eval_, "fault",
                                       "an input was not finite: the bounds hold their last good values "
                                       "(diagnosis() names it)",
                                       fault_value_);
};

}  // namespace

void register_com_viability_bounds(EntityFactory& factory) {
  factory.add<ComViabilityBoundsEntity>("ComViabilityBounds",
                                        "CoM acceleration bounds that keep its capture point inside the support");
}

}  // namespace sotvsa::sot
