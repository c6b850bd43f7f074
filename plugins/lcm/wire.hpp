// Wire checks: which sotvsa message a buffer holds, and whether its lengths add up,
// before the generated decoder sees it.
//
// The one idea: lcm-gen's decoders trust the array lengths written in the message and
// resize their vectors to them, so a corrupt length (say n = 2^31 - 1) would make the
// receive thread allocate gigabytes before failing. Here each length is checked against
// the bytes actually received, so a message reaches decode() only if every array it
// declares is really there and nothing is left over.
#pragma once

#include <cstdint>

namespace sotvsa::lcm {

enum class MessageKind { Vector, Matrix, JointReferences, JointState, RobotState, GraphStatus, Unknown };

// By the 8-byte fingerprint that starts every LCM message; Unknown when it is shorter
// or not one of ours (a foreign type on the channel).
MessageKind kind_of(const void* data, std::uint32_t size);
const char* kind_name(MessageKind kind);  // "sotvsa.vector_t", ...
// Every declared length fits exactly in `size` bytes (true means decode() is safe).
bool well_formed(MessageKind kind, const void* data, std::uint32_t size);
// The `tick` field (every sotvsa message starts fingerprint, utime, tick); needs size >= 24.
std::int64_t tick_of(const void* data);

}  // namespace sotvsa::lcm
