// The subscriber classes, one per message type: each decodes its type into the flat
// payload of SubscriberBase and slices the payload into its outputs.
#include "lcm_entities.hpp"

#include "subscriber.hpp"

#include "sotvsa/kernel/error.hpp"

#include "sotvsa/joint_references_t.hpp"
#include "sotvsa/joint_state_t.hpp"
#include "sotvsa/matrix_t.hpp"
#include "sotvsa/robot_state_t.hpp"
#include "sotvsa/vector_t.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace sotvsa::lcm {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

void check_positive(const std::string& where, std::int64_t n) {
  if (n < 1) throw Error(where + " must be >= 1", where);
}

// Decode with lcm-gen's decoder (the lengths were checked by well_formed()).
template <class Msg>
bool decode_into(Msg& msg, const void* data, std::uint32_t size, std::string& why) {
  if (msg.decode(data, 0, static_cast<int>(size)) < 0) {
    why = std::string("malformed ") + Msg::getTypeName() + " (the decoder refused it)";
    return false;
  }
  return true;
}

std::string size_mismatch(const char* what, std::int64_t got, std::int64_t want) {
  return std::string(what) + " " + std::to_string(got) + " where " + std::to_string(want) + " is declared";
}

// A message's arrays into the payload, back to back in the order given; returns the end.
template <class... Arrays>
double* copy_back_to_back(double* out, const Arrays&... arrays) {
  ((out = std::copy(arrays.begin(), arrays.end(), out)), ...);
  return out;
}

class LcmSubscriber final : public SubscriberBase {
public:
  LcmSubscriber(Graph& g, std::string name)
      : SubscriberBase(g, std::move(name), "LcmSubscriber",
                       "feeds an LCM channel of sotvsa.vector_t into `out`, validated, with a watchdog",
                       MessageKind::Vector) {
    add_parameter("size", size_, "elements of the vector (messages of another size are rejected)",
                  [](const std::int64_t& n) { check_positive("LcmSubscriber.size", n); },
                  [this] { configuration_changed(); });
    make_source(out_);
    configuration_changed();
  }

  ~LcmSubscriber() override { stop_receiving(); }

private:
  std::size_t payload_width() const override { return static_cast<std::size_t>(size_); }
  void update_shapes() override { out_.set_shape({size_, 1}); }
  bool decode(const void* data, std::uint32_t size, double* out, std::int64_t& tick, std::string& why) override {
    if (!decode_into(msg_, data, size, why)) return false;
    if (msg_.n != size_) {
      why = size_mismatch("a vector of", msg_.n, size_);
      return false;
    }
    std::copy(msg_.data.begin(), msg_.data.end(), out);
    tick = msg_.tick;
    return true;
  }

  std::int64_t size_ = 1;
  sotvsa::vector_t msg_{};
  Output<VectorXd>& out_ = add_output<VectorXd>("out", "the received vector (`safe` while timed out)",
                                                [this](VectorXd& v, Tick t) {
                                                  v = Eigen::Map<const VectorXd>(payload(t), size_);
                                                });
};

class LcmMatrixSubscriber final : public SubscriberBase {
public:
  LcmMatrixSubscriber(Graph& g, std::string name)
      : SubscriberBase(g, std::move(name), "LcmMatrixSubscriber",
                       "feeds an LCM channel of sotvsa.matrix_t into `out`, validated, with a watchdog",
                       MessageKind::Matrix) {
    add_parameter("rows", rows_, "rows of the matrix", [](const std::int64_t& n) { check_positive("rows", n); },
                  [this] { configuration_changed(); });
    add_parameter("cols", cols_, "columns of the matrix", [](const std::int64_t& n) { check_positive("cols", n); },
                  [this] { configuration_changed(); });
    make_source(out_);
    configuration_changed();
  }

  ~LcmMatrixSubscriber() override { stop_receiving(); }

private:
  std::size_t payload_width() const override { return static_cast<std::size_t>(rows_ * cols_); }
  void update_shapes() override { out_.set_shape({rows_, cols_}); }
  bool decode(const void* data, std::uint32_t size, double* out, std::int64_t& tick, std::string& why) override {
    if (!decode_into(msg_, data, size, why)) return false;
    if (msg_.rows != rows_ || msg_.cols != cols_) {
      why = "a " + std::to_string(msg_.rows) + "x" + std::to_string(msg_.cols) + " matrix where " +
            std::to_string(rows_) + "x" + std::to_string(cols_) + " is declared";
      return false;
    }
    std::copy(msg_.data.begin(), msg_.data.end(), out);  // both column-major
    tick = msg_.tick;
    return true;
  }

  std::int64_t rows_ = 1, cols_ = 1;
  sotvsa::matrix_t msg_{};
  Output<MatrixXd>& out_ = add_output<MatrixXd>("out", "the received matrix (`safe` while timed out)",
                                                [this](MatrixXd& m, Tick t) {
                                                  m = Eigen::Map<const MatrixXd>(payload(t), rows_, cols_);
                                                });
};

// One field of a per-joint message: the output it feeds and the message's member.
template <class Msg>
struct JointField {
  const char* output;
  const char* doc;
  std::vector<double> Msg::*member;
};

// Per-joint messages, one class for each JointMessage below (Kind): `joints` elements per
// field, the fields back to back in the payload in the order of Kind.fields, each one output.
template <const auto& Kind>
class JointSubscriber final : public SubscriberBase {
public:
  JointSubscriber(Graph& g, std::string name)
      : SubscriberBase(g, std::move(name), Kind.class_name, Kind.doc, Kind.kind) {
    add_parameter("joints", joints_, "number of joints (messages for another number are rejected)",
                  [](const std::int64_t& n) { check_positive("joints", n); }, [this] { configuration_changed(); });
    for (std::size_t k = 0; k < std::size(Kind.fields); ++k) field_output(Kind.fields[k], k);
    configuration_changed();
  }

  ~JointSubscriber() override { stop_receiving(); }

private:
  using Msg = typename std::remove_cvref_t<decltype(Kind)>::Msg;

  // An output that is field `k` of the payload.
  void field_output(const JointField<Msg>& field, std::size_t k) {
    const auto offset = static_cast<std::int64_t>(k);
    auto& o = add_output<VectorXd>(field.output, field.doc, [this, offset](VectorXd& v, Tick t) {
      v = Eigen::Map<const VectorXd>(payload(t) + offset * joints_, joints_);
    });
    make_source(o);
    field_outputs_.push_back(&o);
  }
  std::size_t payload_width() const override {
    return static_cast<std::size_t>(joints_) * std::size(Kind.fields);
  }
  void update_shapes() override {
    for (auto* o : field_outputs_) o->set_shape({joints_, 1});
  }
  bool decode(const void* data, std::uint32_t size, double* out, std::int64_t& tick, std::string& why) override {
    if (!decode_into(msg_, data, size, why)) return false;
    if (msg_.n != joints_) {
      why = size_mismatch("a message for", msg_.n, joints_) + " joints";
      return false;
    }
    for (const auto& field : Kind.fields) out = copy_back_to_back(out, msg_.*field.member);
    tick = msg_.tick;
    return true;
  }

  std::int64_t joints_ = 1;
  Msg msg_{};
  std::vector<Output<VectorXd>*> field_outputs_;
};

// The per-joint message types, as the JointSubscriber of each reads them.
template <class M, std::size_t N>
struct JointMessage {
  using Msg = M;
  const char* class_name;
  const char* doc;
  MessageKind kind;
  JointField<M> fields[N];
};

using sotvsa::joint_references_t;
using sotvsa::joint_state_t;
constexpr JointMessage<joint_references_t, 2> kJointReferences{
    "LcmJointReferencesSubscriber",
    "feeds sotvsa.joint_references_t into tau_ref and stiffness_ref (safe, bounds: tau_ref then stiffness_ref)",
    MessageKind::JointReferences,
    {{"tau_ref", "torque references [N m]", &joint_references_t::tau_ref},
     {"stiffness_ref", "stiffness references [N m/rad]", &joint_references_t::stiffness_ref}}};
constexpr JointMessage<joint_state_t, 4> kJointState{
    "LcmJointStateSubscriber",
    "feeds sotvsa.joint_state_t into q, dq, tau and stiffness (safe, bounds: q, dq, tau, stiffness back to back)",
    MessageKind::JointState,
    {{"q", "joint positions [rad]", &joint_state_t::q},
     {"dq", "joint velocities [rad/s]", &joint_state_t::dq},
     {"tau", "delivered torques [N m]", &joint_state_t::tau},
     {"stiffness", "current stiffnesses [N m/rad]", &joint_state_t::stiffness}}};

// The robot's state for a whole-body stage: q (nq), v (nv), contact (nc), foot_wrench
// (nw), back to back in the payload. A free-floating robot (nq = nv + 1) has its root's
// orientation as a quaternion in q[3..6]: a message whose quaternion is not of unit norm
// (within 1e-6) is rejected, as a value out of bounds is.
class LcmRobotStateSubscriber final : public SubscriberBase {
public:
  LcmRobotStateSubscriber(Graph& g, std::string name)
      : SubscriberBase(g, std::move(name), "LcmRobotStateSubscriber",
                       "feeds sotvsa.robot_state_t into q, v, contact and foot_wrench (safe, bounds: q, v, contact, "
                       "foot_wrench back to back); a free-floating robot's quaternion must be of unit norm",
                       MessageKind::RobotState) {
    auto at_least = [](std::int64_t min, const char* what) {
      return [min, what](const std::int64_t& n) {
        if (n < min) throw Error(std::string("LcmRobotStateSubscriber.") + what + " must be >= " + std::to_string(min),
                                 std::string("LcmRobotStateSubscriber.") + what);
      };
    };
    auto changed = [this] { configuration_changed(); };
    add_parameter("nq", nq_, "configuration size (a free-floating robot: 7 + joints)", at_least(1, "nq"), changed);
    add_parameter("nv", nv_, "velocity size (a free-floating robot: 6 + joints)", at_least(1, "nv"), changed);
    add_parameter("contacts", nc_, "ground contact points in `contact`", at_least(0, "contacts"), changed);
    add_parameter("wrenches", nw_, "values in `foot_wrench` (6 per foot)", at_least(0, "wrenches"), changed);
    for (OutputBase* o : {static_cast<OutputBase*>(&q_), static_cast<OutputBase*>(&v_),
                          static_cast<OutputBase*>(&contact_), static_cast<OutputBase*>(&foot_wrench_)})
      make_source(*o);
    configuration_changed();
  }

  ~LcmRobotStateSubscriber() override { stop_receiving(); }

private:
  std::size_t payload_width() const override { return static_cast<std::size_t>(nq_ + nv_ + nc_ + nw_); }
  void update_shapes() override {
    q_.set_shape({nq_, 1});
    v_.set_shape({nv_, 1});
    contact_.set_shape({nc_, 1});
    foot_wrench_.set_shape({nw_, 1});
  }
  bool decode(const void* data, std::uint32_t size, double* out, std::int64_t& tick, std::string& why) override {
    if (!decode_into(msg_, data, size, why)) return false;
    if (msg_.nq != nq_ || msg_.nv != nv_) {
      why = "a state of nq = " + std::to_string(msg_.nq) + ", nv = " + std::to_string(msg_.nv) + " where nq = " +
            std::to_string(nq_) + ", nv = " + std::to_string(nv_) + " is declared";
      return false;
    }
    if (msg_.nc != nc_) {
      why = size_mismatch("a state with", msg_.nc, nc_) + " contact points";
      return false;
    }
    if (msg_.nw != nw_) {
      why = size_mismatch("a state with", msg_.nw, nw_) + " foot wrench values";
      return false;
    }
    if (nq_ == nv_ + 1 && nq_ >= 7) {  // free flyer: x y z qx qy qz qw, joints
      const double norm = std::sqrt(msg_.q[3] * msg_.q[3] + msg_.q[4] * msg_.q[4] + msg_.q[5] * msg_.q[5] +
                                    msg_.q[6] * msg_.q[6]);
      if (!(std::abs(norm - 1.0) <= 1e-6)) {
        why = "the root's quaternion q[3..6] has norm " + std::to_string(norm) + ", not 1";
        return false;
      }
    }
    copy_back_to_back(out, msg_.q, msg_.v, msg_.contact, msg_.foot_wrench);
    tick = msg_.tick;
    return true;
  }
  // An output that is `n` payload values from `offset` on (both read at the call: they
  // follow the parameters).
  template <class Offset, class Size>
  Output<VectorXd>& slice(const std::string& name, const std::string& doc, Offset offset, Size n) {
    return add_output<VectorXd>(name, doc, [this, offset, n](VectorXd& v, Tick t) {
      v = Eigen::Map<const VectorXd>(payload(t) + offset(), n());
    });
  }

  std::int64_t nq_ = 1, nv_ = 1, nc_ = 0, nw_ = 0;
  sotvsa::robot_state_t msg_{};
  Output<VectorXd>& q_ = slice("q", "configuration (a free-floating robot: x y z qx qy qz qw, joints)",
                               [] { return std::int64_t{0}; }, [this] { return nq_; });
  Output<VectorXd>& v_ = slice("v", "velocity (a free-floating robot: root linear, angular in root axes, joints)",
                               [this] { return nq_; }, [this] { return nv_; });
  Output<VectorXd>& contact_ = slice("contact", "1 where a ground contact point touches, else 0",
                                     [this] { return nq_ + nv_; }, [this] { return nc_; });
  Output<VectorXd>& foot_wrench_ = slice("foot_wrench", "ground wrench on each foot (6 each: force, moment)",
                                         [this] { return nq_ + nv_ + nc_; }, [this] { return nw_; });
};

}  // namespace

void register_subscribers(EntityFactory& factory) {
  factory.add<LcmSubscriber>("LcmSubscriber", "an LCM channel of vectors into a signal (validated, watchdog)");
  factory.add<LcmMatrixSubscriber>("LcmMatrixSubscriber", "an LCM channel of matrices into a signal");
  factory.add<JointSubscriber<kJointReferences>>(kJointReferences.class_name,
                                                 "joint references (tau_ref, stiffness_ref) from LCM");
  factory.add<JointSubscriber<kJointState>>(kJointState.class_name, "joint state (q, dq, tau, stiffness) from LCM");
  factory.add<LcmRobotStateSubscriber>("LcmRobotStateSubscriber",
                                       "a whole-body robot state (q, v, contact, foot_wrench) from LCM");
}

}  // namespace sotvsa::lcm
