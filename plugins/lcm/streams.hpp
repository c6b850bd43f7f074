// Streams: what one published channel carries, in two halves that never meet on the
// same thread.
//
// sample() runs in the tick: it copies the stream's signals at t into its columns of a
// preallocated ring row (write_flat: no allocation, no lock). encode() runs on the
// writer thread: it fills the stream's preallocated LCM message from a row and encodes
// it. The layout (how many doubles each signal flattens to, a matrix's shape) is fixed
// by layout() before a run, which is where a bad size is reported, not in the tick.
#pragma once

#include "sotvsa/kernel/signal.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace sotvsa::lcm {

class Stream {
public:
  Stream(std::string channel, std::vector<SignalBase*> signals);
  virtual ~Stream() = default;

  const std::string& channel() const { return channel_; }
  const std::vector<SignalBase*>& signals() const { return signals_; }
  // A signal is being deleted: its columns become NaN from now on.
  void forget(const SignalBase& signal);

  // Fix the layout from the signals' values at t (may allocate and throw Error).
  virtual void layout(Tick t);
  std::size_t width() const { return width_; }

  // Tick side: copy the values at t into row[0 .. width()).
  void sample(Tick t, double* row) const;
  // Writer side: the encoded message of one row.
  virtual const std::vector<std::uint8_t>& encode(const double* row, Tick tick, std::int64_t utime) = 0;

protected:
  template <class Msg>
  const std::vector<std::uint8_t>& encoded(const Msg& msg) {
    bytes_.resize(static_cast<std::size_t>(msg.getEncodedSize()));
    msg.encode(bytes_.data(), 0, static_cast<int>(bytes_.size()));
    return bytes_;
  }
  std::string channel_;
  std::vector<SignalBase*> signals_;
  std::vector<Eigen::Index> widths_;
  std::size_t width_ = 0;
  std::vector<std::uint8_t> bytes_;
};

// double, int, bool or vector -> sotvsa.vector_t; matrix -> sotvsa.matrix_t.
std::unique_ptr<Stream> make_value_stream(SignalBase& signal, std::string channel);
// Two vectors of the same size -> sotvsa.joint_references_t.
std::unique_ptr<Stream> make_joint_references_stream(SignalBase& tau_ref, SignalBase& stiffness_ref,
                                                     std::string channel);
// Four vectors of the same size -> sotvsa.joint_state_t.
std::unique_ptr<Stream> make_joint_state_stream(SignalBase& q, SignalBase& dq, SignalBase& tau,
                                                SignalBase& stiffness, std::string channel);
// Four vectors of any sizes (q, v, contact points, foot wrenches) -> sotvsa.robot_state_t.
std::unique_ptr<Stream> make_robot_state_stream(SignalBase& q, SignalBase& v, SignalBase& contact,
                                                SignalBase& foot_wrench, std::string channel);

}  // namespace sotvsa::lcm
