// TaskFeature: the desired acceleration of one task from references, by the PD law
//   ddx_ref = a_ref + kp e + kd (v_ref - J dq)
// with e the task error (sot::pd_acceleration, sot::frame_error), and the task's rows of
// the Jacobian and drift, ready to plug into SotTorqueSolver's <task>_J, <task>_drift,
// <task>_ddx_ref.
//
// `kind` says what the feature is:
//   "vector"       any vector feature (CoM, posture): e = p_ref - p, all rows of J
//   "position"     a frame's origin: e = p_ref - p from the placements, rows 0-2 of J
//   "orientation"  a frame's orientation: e = log(R_ref R^T) (world axes), rows 3-5 of J
//   "frame"        both (6 rows), for world-aligned Jacobians (RobotDynamics <frame>_J)
// Inputs J, drift, dq (robot velocity) are always read; p and p_ref (vectors) for
// "vector", placement and placement_ref (4x4) otherwise. v_ref and a_ref are optional
// (an empty vector, the default, means zero).
#include "sot_entities.hpp"
#include "word_parameter.hpp"

#include "sot/math/task_reference.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

namespace sotvsa::sot {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

class TaskFeature final : public Entity {
public:
  TaskFeature(Graph& g, std::string name)
      : Entity(g, std::move(name), "TaskFeature", "PD desired acceleration of a task (vector, frame position/orientation)") {
    add_parameter("kind", kind_, "\"vector\", \"position\", \"orientation\" or \"frame\"",
                  one_of("TaskFeature.kind", {"vector", "position", "orientation", "frame"}));
    add_parameter("kp", kp_, "stiffness gain [1/s^2]", [](const double& k) {
      if (!(k >= 0)) throw Error("kp must be >= 0", "TaskFeature.kp");
    });
    add_parameter("kd", kd_, "damping gain [1/s]", [](const double& k) {
      if (!(k >= 0)) throw Error("kd must be >= 0", "TaskFeature.kd");
    });
    // The measurement and the reference are placeholders until plugged; the reference's
    // derivatives are optional (empty: zero), so they have defaults.
    for (auto* in : {&p_, &p_ref_}) in->set_constant(VectorXd());
    for (auto* in : {&v_ref_, &a_ref_}) in->set_default(VectorXd());
    placement_.set_constant(MatrixXd(MatrixXd::Identity(4, 4)));
    placement_ref_.set_constant(MatrixXd(MatrixXd::Identity(4, 4)));
    placement_.set_shape({4, 4});
    placement_ref_.set_shape({4, 4});
  }

private:
  // Rows of the full feature (J, drift) that the kind uses.
  Eigen::Index first_row() const { return kind_ == "orientation" ? 3 : 0; }
  Eigen::Index rows(Eigen::Index full) const { return kind_ == "vector" ? full : (kind_ == "frame" ? 6 : 3); }

  [[noreturn]] void size_error(const SignalBase& s, Eigen::Index got, Eigen::Index want, Tick t) const {
    throw Error(s.path() + " has " + std::to_string(got) + " rows, expected " + std::to_string(want) + " (kind \"" +
                    kind_ + "\")",
                s.path() + " at tick " + std::to_string(t), "plug a signal of the expected size");
  }
  // An optional vector: empty means zero; otherwise it must have m rows.
  double optional_at(Input<VectorXd>& in, Tick t, Eigen::Index m, Eigen::Index k) const {
    const VectorXd& v = in(t);
    if (v.size() == 0) return 0.0;
    if (v.size() != m) size_error(in, v.size(), m, t);
    return v(k);
  }

  void compute(Tick t) {
    const MatrixXd& J = J_(t);
    const VectorXd& drift = drift_(t);
    const VectorXd& dq = dq_(t);
    if (kind_ != "vector" && J.rows() != 6) size_error(J_, J.rows(), 6, t);
    const Eigen::Index m = rows(J.rows()), r0 = first_row();
    if (drift.size() != J.rows()) size_error(drift_, drift.size(), J.rows(), t);
    if (dq.size() != J.cols()) size_error(dq_, dq.size(), J.cols(), t);
    Jtask_.resize(m, J.cols());  // no-ops once the sizes are settled
    drift_task_.resize(m);
    error_.resize(m);
    ddx_.resize(m);
    Jtask_ = J.middleRows(r0, m);
    drift_task_ = drift.segment(r0, m);
    if (kind_ == "vector") {
      const VectorXd& p = p_(t);
      const VectorXd& p_ref = p_ref_(t);
      if (p.size() != m) size_error(p_, p.size(), m, t);
      if (p_ref.size() != m) size_error(p_ref_, p_ref.size(), m, t);
      error_ = p_ref - p;
    } else {
      const MatrixXd& P = placement_(t);
      const MatrixXd& P_ref = placement_ref_(t);
      if (P.rows() != 4 || P.cols() != 4) size_error(placement_, P.rows(), 4, t);
      if (P_ref.rows() != 4 || P_ref.cols() != 4) size_error(placement_ref_, P_ref.rows(), 4, t);
      const Eigen::Matrix4d T = P, T_ref = P_ref;
      const Eigen::Matrix<double, 6, 1> e = frame_error(T_ref, T);
      error_ = e.segment(r0, m);
    }
    for (Eigen::Index k = 0; k < m; ++k) {
      const double v = Jtask_.row(k).dot(dq);
      ddx_(k) = optional_at(a_ref_, t, m, k) + kp_ * error_(k) + kd_ * (optional_at(v_ref_, t, m, k) - v);
    }
  }

  std::string kind_ = "vector";
  double kp_ = 100.0, kd_ = 20.0;
  MatrixXd Jtask_;
  VectorXd drift_task_, error_, ddx_;

  Input<MatrixXd>& J_ = add_input<MatrixXd>("J", "Jacobian of the feature (frames: 6 x nv, linear; angular)");
  Input<VectorXd>& drift_ = add_input<VectorXd>("drift", "Jdot dq of the feature");
  Input<VectorXd>& dq_ = add_input<VectorXd>("dq", "robot velocity (nv)");
  Input<VectorXd>& p_ = add_input<VectorXd>("p", "measured feature (kind \"vector\")");
  Input<VectorXd>& p_ref_ = add_input<VectorXd>("p_ref", "reference feature (kind \"vector\")");
  Input<MatrixXd>& placement_ = add_input<MatrixXd>("placement", "measured 4x4 placement (frame kinds)");
  Input<MatrixXd>& placement_ref_ = add_input<MatrixXd>("placement_ref", "reference 4x4 placement (frame kinds)");
  Input<VectorXd>& v_ref_ = add_input<VectorXd>("v_ref", "reference task velocity (empty: 0)");
  Input<VectorXd>& a_ref_ = add_input<VectorXd>("a_ref", "feed-forward task acceleration (empty: 0)");
  // One evaluation per tick computes all four outputs.
  Output<std::int64_t>& eval_ =
      add_shared_computation("evaluate", "computes the outputs (count)", [this](Tick t) { compute(t); });
  Output<MatrixXd>& J_out_ = add_output_of(eval_, "task_J", "the task's rows of J", Jtask_);
  Output<VectorXd>& drift_out_ = add_output_of(eval_, "task_drift", "the task's rows of the drift", drift_task_);
  Output<VectorXd>& ddx_out_ = add_output_of(eval_, "ddx_ref", "desired task acceleration", ddx_);
  Output<VectorXd>& error_out_ = add_output_of(eval_, "error", "task error e", error_);
};

}  // namespace

void register_task_feature(EntityFactory& factory) {
  factory.add<TaskFeature>("TaskFeature", "PD desired acceleration of a task from references");
}

}  // namespace sotvsa::sot
