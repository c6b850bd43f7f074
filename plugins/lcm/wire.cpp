#include "wire.hpp"

#include "sotvsa/graph_status_t.hpp"
#include "sotvsa/joint_references_t.hpp"
#include "sotvsa/joint_state_t.hpp"
#include "sotvsa/matrix_t.hpp"
#include "sotvsa/robot_state_t.hpp"
#include "sotvsa/vector_t.hpp"

#include <cstring>

namespace sotvsa::lcm {

namespace {

// Big-endian reader that never reads past the end (LCM's wire order).
struct Reader {
  const std::uint8_t* p;
  std::uint32_t left;
  bool ok = true;

  bool skip(std::uint32_t n) {
    if (!ok || n > left) return ok = false;
    p += n;
    left -= n;
    return true;
  }
  std::int64_t i64() {
    if (!ok || left < 8) {
      ok = false;
      return 0;
    }
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
    skip(8);
    return static_cast<std::int64_t>(v);
  }
  std::int32_t i32() {
    if (!ok || left < 4) {
      ok = false;
      return 0;
    }
    const std::uint32_t v = (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
    skip(4);
    return static_cast<std::int32_t>(v);
  }
  // LCM strings: int32 length including the terminating NUL, then the bytes.
  void string() {
    const std::int32_t n = i32();
    if (!ok || n < 1 || static_cast<std::uint32_t>(n) > left || p[n - 1] != 0) {
      ok = false;
      return;
    }
    skip(static_cast<std::uint32_t>(n));
  }
  // `count` doubles; false for a negative count or one larger than what is left.
  void doubles(std::int64_t count) {
    if (count < 0 || count > left / 8) {
      ok = false;
      return;
    }
    skip(static_cast<std::uint32_t>(count * 8));
  }
  bool done() const { return ok && left == 0; }
};

}  // namespace

MessageKind kind_of(const void* data, std::uint32_t size) {
  if (size < 8) return MessageKind::Unknown;
  Reader r{static_cast<const std::uint8_t*>(data), size};
  const std::int64_t hash = r.i64();
  if (hash == sotvsa::vector_t::getHash()) return MessageKind::Vector;
  if (hash == sotvsa::matrix_t::getHash()) return MessageKind::Matrix;
  if (hash == sotvsa::joint_references_t::getHash()) return MessageKind::JointReferences;
  if (hash == sotvsa::joint_state_t::getHash()) return MessageKind::JointState;
  if (hash == sotvsa::robot_state_t::getHash()) return MessageKind::RobotState;
  if (hash == sotvsa::graph_status_t::getHash()) return MessageKind::GraphStatus;
  return MessageKind::Unknown;
}

const char* kind_name(MessageKind kind) {
  switch (kind) {
    case MessageKind::Vector: return "sotvsa.vector_t";
    case MessageKind::Matrix: return "sotvsa.matrix_t";
    case MessageKind::JointReferences: return "sotvsa.joint_references_t";
    case MessageKind::JointState: return "sotvsa.joint_state_t";
    case MessageKind::RobotState: return "sotvsa.robot_state_t";
    case MessageKind::GraphStatus: return "sotvsa.graph_status_t";
    case MessageKind::Unknown: break;
  }
  return "an unknown type";
}

bool well_formed(MessageKind kind, const void* data, std::uint32_t size) {
  Reader r{static_cast<const std::uint8_t*>(data), size};
  r.skip(8 + 8 + 8);  // fingerprint, utime, tick
  switch (kind) {
    case MessageKind::Vector: {
      r.string();
      r.doubles(r.i32());
      break;
    }
    case MessageKind::Matrix: {
      r.string();
      const std::int64_t rows = r.i32(), cols = r.i32(), n = r.i32();
      if (rows < 0 || cols < 0 || n != rows * cols) return false;
      r.doubles(n);
      break;
    }
    case MessageKind::JointReferences: r.doubles(2 * std::int64_t{r.i32()}); break;
    case MessageKind::JointState: r.doubles(4 * std::int64_t{r.i32()}); break;
    case MessageKind::RobotState: {
      const std::int64_t nq = r.i32(), nv = r.i32();
      r.doubles(nq);
      r.doubles(nv);
      r.doubles(r.i32());  // nc, contact
      r.doubles(r.i32());  // nw, foot_wrench
      break;
    }
    case MessageKind::GraphStatus:
      r.string();
      r.skip(4 * 8);
      break;
    case MessageKind::Unknown: return false;
  }
  return r.done();
}

std::int64_t tick_of(const void* data) {
  Reader r{static_cast<const std::uint8_t*>(data) + 16, 8};
  return r.i64();
}

}  // namespace sotvsa::lcm
