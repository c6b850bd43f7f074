// CapturePointCom: the CoM task's reference acceleration from the capture point
// (sot::capture_point_com_acceleration, math/capture_point_law.hpp): the CoP that brings
// the capture point back to the reference at rate `gain`, clamped into the support box,
// and the CoM acceleration that CoP gives; the height by a PD. Plug its ddx_ref into
// SotTorqueSolver's com_ddx_ref in place of a TaskFeature's.
//
//   cp = new("CapturePointCom", "cp", {com_height = 0.817, gain = 10})
//   cp.support = {x_min, x_max, y_min, y_max}       -- world [m], margins included
//   plug(model.com, cp.com); plug(model.Jcom, cp.J); plug(robot.v, cp.dq); cp.com_ref = c0
//   plug(cp.ddx_ref, sot.com_ddx_ref)
//   cp.mass = 58; plug(am.ddx_ref, cp.angular_momentum_rate)  -- with an angular-momentum task
//   cp:push_bound(mass, edge_distance, duration)    -- the LIP's bound at com_height [N]
#include "sot_entities.hpp"

#include "sot/math/capture_point_law.hpp"
#include "sot/math/linear_inverted_pendulum.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <cmath>
#include <stdexcept>

namespace sotvsa::sot {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

class CapturePointCom final : public Entity {
public:
  CapturePointCom(Graph& g, std::string name)
      : Entity(g, std::move(name), "CapturePointCom",
               "the CoM's reference acceleration from its capture point, the CoP kept in the support") {
    auto checked = [this](const char* pname, double& field, const char* doc, auto check) {
      add_parameter(pname, field, doc, [pname, check](const double& v) {
        if (!check(v)) throw Error(std::string(pname) + " is " + std::to_string(v), std::string("CapturePointCom.") + pname,
                                   "give a positive, finite value (kp_z, kd_z: >= 0)");
      }, [this] { update_law(); });
    };
    auto positive = [](double v) { return v > 0 && std::isfinite(v); };
    auto non_negative = [](double v) { return v >= 0 && std::isfinite(v); };
    checked("com_height", com_height_, "the pendulum's height z above the ground: omega = sqrt(gravity / z) [m]",
            positive);
    checked("gravity", gravity_, "g [m/s^2]", positive);
    checked("mass", law_.mass, "the robot's mass, for the angular momentum's term (0: off) [kg]", non_negative);
    checked("gain", law_.gain, "k: the capture point converges as e^{-k t} while the CoP is inside [1/s]", positive);
    checked("kp_z", law_.kp_z, "the height's PD stiffness [1/s^2]", non_negative);
    checked("kd_z", law_.kd_z, "the height's PD damping [1/s]", non_negative);
    add_parameter("support", support_, "the CoP's box {x_min, x_max, y_min, y_max}, world [m] (the support less margins)",
                  [](const VectorXd& s) {
                    if (s.size() != 4 || !(s(0) <= s(1)) || !(s(2) <= s(3)) || !s.allFinite())
                      throw Error("support must be 4 finite values {x_min, x_max, y_min, y_max} with min <= max",
                                  "CapturePointCom.support", "give the support polygon's box, e.g. {-0.1, 0.13, -0.13, 0.13}");
                  },
                  [this] { update_law(); });
    // The linear inverted pendulum's push bound at this height (linear_inverted_pendulum.hpp),
    // what a push sweep compares the robot with.
    add_typed_command("push_bound",
                      "the largest constant force [N] over `duration` s that the LIP of this com_height and `mass` "
                      "survives at rest `edge_distance` from the support's edge, its CoP on that edge from the onset",
                      {{"mass", "kg"}, {"edge_distance", "m"}, {"duration", "s"}},
                      [this](double mass, double edge_distance, double duration) {
                        try {
                          return lip_push_bound(LinearInvertedPendulum{mass, com_height_, gravity_}, edge_distance,
                                                duration);
                        } catch (const std::invalid_argument& e) {
                          throw Error(e.what(), this->name() + ":push_bound", "give a positive mass and duration");
                        }
                      });
    com_ref_.set_constant(VectorXd());
    L_dot_ref_.set_default(VectorXd());
    com_.set_shape({3, 1});
    update_law();
  }

private:
  void update_law() {
    law_.omega = std::sqrt(gravity_ / com_height_);
    law_.gravity = gravity_;
    law_.support_min = Eigen::Vector2d(support_(0), support_(2));
    law_.support_max = Eigen::Vector2d(support_(1), support_(3));
    law_.validate();  // the parameters' own checks make this hold
  }
  [[noreturn]] void size_error(const SignalBase& s, Eigen::Index got, Eigen::Index want, Tick t) const {
    throw Error(s.path() + " has " + std::to_string(got) + " rows, expected " + std::to_string(want),
                s.path() + " at tick " + std::to_string(t), "plug a signal of the expected size");
  }
  void compute(Tick t) {
    const VectorXd& c = com_(t);
    const VectorXd& c_ref = com_ref_(t);
    const MatrixXd& J = J_(t);
    const VectorXd& dq = dq_(t);
    if (c.size() != 3) size_error(com_, c.size(), 3, t);
    if (c_ref.size() != 3) size_error(com_ref_, c_ref.size(), 3, t);
    if (J.rows() != 3) size_error(J_, J.rows(), 3, t);
    if (dq.size() != J.cols()) size_error(dq_, dq.size(), J.cols(), t);
    const VectorXd& L_dot = L_dot_ref_(t);
    if (L_dot.size() != 0 && L_dot.size() != 3) size_error(L_dot_ref_, L_dot.size(), 3, t);
    Eigen::Vector3d c_dot;
    c_dot.noalias() = J * dq;  // into fixed-size storage: no allocation
    const Eigen::Vector3d L_dot_ref = L_dot.size() == 3 ? Eigen::Vector3d(L_dot) : Eigen::Vector3d::Zero();
    capture_point_com_acceleration(law_, c, c_dot, c_ref, command_, L_dot_ref);
  }

  double com_height_ = 0.8, gravity_ = 9.81;
  VectorXd support_ = (VectorXd(4) << -0.1, 0.1, -0.1, 0.1).finished();
  CapturePointLaw law_;
  CapturePointCommand command_;

  Input<VectorXd>& com_ = add_input<VectorXd>("com", "centre of mass (3), world [m]");
  Input<MatrixXd>& J_ = add_input<MatrixXd>("J", "3 x nv CoM Jacobian (c' = J dq)");
  Input<VectorXd>& dq_ = add_input<VectorXd>("dq", "robot velocity (nv)");
  Input<VectorXd>& com_ref_ = add_input<VectorXd>("com_ref", "the CoM's rest reference (3): xi_ref = its x, y");
  Input<VectorXd>& L_dot_ref_ = add_input<VectorXd>(
      "angular_momentum_rate", "the angular momentum's rate about the CoM asked of the stage (3, world) [N m]; with "
                               "mass > 0 the CoM's acceleration keeps the CoP put while it is made (empty: 0)");
  Output<std::int64_t>& eval_ = add_shared_computation("evaluate", "computes the outputs (count)",
                                                        [this](Tick t) { compute(t); });
  Output<VectorXd>& ddx_ref_ = add_output_of(eval_, "ddx_ref", "the CoM's reference acceleration (3)", command_.ddc);
  Output<VectorXd>& capture_point_ =
      add_output_of(eval_, "capture_point", "xi = c + c'/omega (x, y)", command_.capture_point);
  Output<VectorXd>& cop_ = add_output_of(eval_, "cop", "the CoP the law asks for (x, y), inside the box", command_.cop);
  Output<bool>& saturated_ =
      add_output_of(eval_, "saturated", "the CoP the law wanted was outside the box (clamped)", command_.saturated);
};

}  // namespace

void register_capture_point_com(EntityFactory& factory) {
  factory.add<CapturePointCom>("CapturePointCom", "the CoM's reference acceleration from its capture point");
}

}  // namespace sotvsa::sot
