// Fuzz target: any bytes arriving on an LCM channel, as sot-vsa's subscribers take them.
//
// Two properties, besides ASan/UBSan finding nothing:
// - the wire checks are what make lcm-gen's decoders safe (they trust the lengths in the
//   message): whatever well_formed() accepts, the decoder of that type reads exactly, to
//   the last byte;
// - each subscriber (vector, matrix, joint references, joint state, robot state) accounts for every
//   message exactly once: accepted, or rejected for one reason.
// A violation prints what was seen and aborts, which libFuzzer records as a crash.
#include "subscriber.hpp"
#include "wire.hpp"

#include "lcm_entities.hpp"

#include "sotvsa/graph_status_t.hpp"
#include "sotvsa/joint_references_t.hpp"
#include "sotvsa/joint_state_t.hpp"
#include "sotvsa/matrix_t.hpp"
#include "sotvsa/robot_state_t.hpp"
#include "sotvsa/vector_t.hpp"

#include "sotvsa/kernel/factory.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

using namespace sotvsa;
using namespace sotvsa::lcm;

namespace {

template <class Msg>
int decoded_bytes(const std::uint8_t* data, std::uint32_t size) {
  Msg msg{};
  return msg.decode(data, 0, static_cast<int>(size));
}

int decode_as(MessageKind kind, const std::uint8_t* data, std::uint32_t size) {
  switch (kind) {
    case MessageKind::Vector: return decoded_bytes<sotvsa::vector_t>(data, size);
    case MessageKind::Matrix: return decoded_bytes<sotvsa::matrix_t>(data, size);
    case MessageKind::JointReferences: return decoded_bytes<sotvsa::joint_references_t>(data, size);
    case MessageKind::JointState: return decoded_bytes<sotvsa::joint_state_t>(data, size);
    case MessageKind::RobotState: return decoded_bytes<sotvsa::robot_state_t>(data, size);
    case MessageKind::GraphStatus: return decoded_bytes<sotvsa::graph_status_t>(data, size);
    case MessageKind::Unknown: break;
  }
  return -1;
}

// One subscriber of each kind, subscribed on a private memq:// channel nobody publishes
// on, so that only this thread hands them messages.
struct Subscribers {
  Graph graph;
  std::vector<SubscriberBase*> all;

  Subscribers() {
    EntityFactory& f = EntityFactory::instance();
    f.set_current_plugin("lcm (linked into the fuzzer)");
    register_subscribers(f);
    f.set_current_plugin("kernel");
    add("LcmSubscriber", "vec", {{"size", 3}}, 3);
    add("LcmMatrixSubscriber", "mat", {{"rows", 2}, {"cols", 3}}, 0);
    add("LcmJointReferencesSubscriber", "ref", {{"joints", 4}}, 8);
    add("LcmJointStateSubscriber", "st", {{"joints", 4}}, 0);
    add("LcmRobotStateSubscriber", "rs", {{"nq", 10}, {"nv", 9}, {"contacts", 2}, {"wrenches", 6}}, 27);
  }
  void add(const char* cls, const char* name, std::vector<std::pair<const char*, std::int64_t>> sizes,
           Eigen::Index bounded) {
    Entity& e = graph.create(cls, name);
    e.set_parameter("url", Value(std::string("memq://")));
    e.set_parameter("channel", Value(std::string("SOTVSA_FUZZ_NOBODY_PUBLISHES")));
    for (const auto& [k, v] : sizes) e.set_parameter(k, Value(v));
    if (bounded > 0) {  // bounds too: their check is part of the validation
      e.set_parameter("lower", Value(Eigen::VectorXd::Constant(bounded, -100.0).eval()));
      e.set_parameter("upper", Value(Eigen::VectorXd::Constant(bounded, 100.0).eval()));
    }
    e.call("subscribe", {});
    all.push_back(&dynamic_cast<SubscriberBase&>(e));
  }
};

[[noreturn]] void violated(const char* what, MessageKind kind, std::uint32_t size, long detail) {
  std::fprintf(stderr, "fuzz_lcm_messages: %s (a %s of %u bytes; %ld)\n", what, kind_name(kind), size, detail);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Subscribers subscribers;
  if (size > (1u << 20)) return 0;
  const auto n = static_cast<std::uint32_t>(size);

  const MessageKind kind = kind_of(data, n);
  if (kind != MessageKind::Unknown && well_formed(kind, data, n)) {
    const int used = decode_as(kind, data, n);
    if (used != static_cast<int>(n)) violated("well_formed() accepted what the decoder does not read exactly", kind, n, used);
    (void)tick_of(data);
  }

  for (SubscriberBase* s : subscribers.all) {
    const std::uint64_t before = s->accepted() + s->rejected();
    s->on_message(data, n, "SOTVSA_FUZZ_NOBODY_PUBLISHES");
    const std::uint64_t after = s->accepted() + s->rejected();
    if (after != before + 1)
      violated("a subscriber did not count the message exactly once", kind, n, static_cast<long>(after - before));
  }
  return 0;
}
