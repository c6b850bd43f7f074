// Reference generators of time: Step, PulseTrain, Polynomial (segment), Sine, each a
// vector of `size` equal elements, out(t) = offset + amplitude * shape(t * dt); and
// HermiteSegment, a vector trajectory with its velocity and acceleration (task references).
#include "std_entities.hpp"

#include "finite.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/error.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace sotvsa::std_entities {
namespace {

using Eigen::VectorXd;

class Generator : public Entity {
protected:
  Generator(Graph& g, std::string name, std::string cls, std::string doc)
      : Entity(g, std::move(name), std::move(cls), std::move(doc)) {
    add_parameter("size", size_, "number of (equal) elements of out", [](const std::int64_t& n) {
      if (n < 1) throw Error("size must be >= 1", "size");
    }, [this] { out_.set_shape({size_, 1}); });
    add_parameter("offset", offset_, "value added to the shape", check_finite);
    add_parameter("amplitude", amplitude_, "scale of the shape", check_finite);
    out_.depends_on({});
    out_.set_time_dependent(true);
    out_.set_shape({1, 1});
  }
  virtual double shape(double seconds) const = 0;

  std::int64_t size_ = 1;
  double offset_ = 0.0, amplitude_ = 1.0;

private:
  Output<VectorXd>& out_ = add_output<VectorXd>("out", "offset + amplitude * shape(time)", [this](VectorXd& out, Tick t) {
    out.setConstant(size_, offset_ + amplitude_ * shape(static_cast<double>(t) * graph().dt()));
  });
};

class Step final : public Generator {
public:
  Step(Graph& g, std::string name) : Generator(g, std::move(name), "Step", "0 before `start` s, 1 from then on") {
    add_parameter("start", start_, "time of the step [s] (inf: never)", check_not_nan);
  }

private:
  double shape(double s) const override { return s >= start_ ? 1.0 : 0.0; }
  double start_ = 0.0;
};

class PulseTrain final : public Generator {
public:
  PulseTrain(Graph& g, std::string name)
      : Generator(g, std::move(name), "PulseTrain", "1 during the first `duty` fraction of each `period`, from `start`") {
    add_parameter("start", start_, "time of the first pulse [s] (inf: never)", check_not_nan);
    add_parameter("period", period_, "pulse period [s]", [](const double& p) {
      if (!(p > 0 && std::isfinite(p))) throw Error("period must be finite and > 0 s", "PulseTrain.period");
    });
    add_parameter("duty", duty_, "fraction of the period at 1", [](const double& d) {
      if (!(d >= 0 && d <= 1)) throw Error("duty must be in [0, 1]", "PulseTrain.duty");
    });
  }

private:
  double shape(double s) const override {
    // Position in periods since start. t * dt is rounded, so an edge that falls on a
    // tick can come out a hair early (fmod then gave a phase of ~1: the rising edge was
    // late by one tick). Edges within 1e-9 period of the position count as reached.
    constexpr double kEdge = 1e-9;
    const double x = (s - start_) / period_;
    if (x < -kEdge) return 0.0;
    const double phase = x - std::floor(x + kEdge);  // in [-kEdge, 1 - kEdge)
    return phase < duty_ - kEdge ? 1.0 : 0.0;
  }
  double start_ = 0.0, period_ = 0.02, duty_ = 0.5;
};

class Polynomial final : public Generator {
public:
  Polynomial(Graph& g, std::string name)
      : Generator(g, std::move(name), "Polynomial",
                  "sum c[i] (s - start)^i on [start, stop], held at its end values outside") {
    add_parameter("coefficients", coefficients_, "c[0], c[1], ... (ascending powers of s - start)",
                  check_all_finite<VectorXd>);
    add_parameter("start", start_, "start of the segment [s]", check_finite);
    add_parameter("stop", stop_, "end of the segment [s]", check_finite);
    add_typed_command("cubic", "set a smooth cubic from `from` to `to` over [t0, t1] with zero end slopes",
                {{"from", "value at t0"}, {"to", "value at t1"}, {"t0", "start [s]"}, {"t1", "end [s], > t0"}},
                [this](double from, double to, double t0, double t1) {
                  if (!(t1 > t0)) throw Error("t1 must be greater than t0", this->name() + ":cubic");
                  if (!(std::isfinite(from) && std::isfinite(to) && std::isfinite(t0) && std::isfinite(t1)))
                    throw Error("from, to, t0 and t1 must be finite numbers", this->name() + ":cubic");
                  const double T = t1 - t0, d = to - from;
                  coefficients_.resize(4);
                  coefficients_ << from, 0.0, 3.0 * d / (T * T), -2.0 * d / (T * T * T);
                  start_ = t0;
                  stop_ = t1;
                  touch_parameters();
                });
  }

private:
  double shape(double s) const override {
    // std::clamp is undefined for stop < start (they are set one at a time): hold at start.
    const double tau = std::clamp(s, start_, std::max(start_, stop_)) - start_;
    double v = 0.0;
    for (Eigen::Index i = coefficients_.size() - 1; i >= 0; --i) v = v * tau + coefficients_[i];  // Horner
    return v;
  }
  VectorXd coefficients_ = VectorXd::Zero(1);
  double start_ = 0.0, stop_ = 1.0;
};

class Sine final : public Generator {
public:
  Sine(Graph& g, std::string name) : Generator(g, std::move(name), "Sine", "sin(2 pi frequency s + phase)") {
    add_parameter("frequency", frequency_, "[Hz]", check_finite);
    add_parameter("phase", phase_, "[rad]", check_finite);
  }

private:
  double shape(double s) const override { return std::sin(2.0 * std::numbers::pi * frequency_ * s + phase_); }
  double frequency_ = 1.0, phase_ = 0.0;
};

// A cubic Hermite segment of vectors: p(t) from (p0, v0) at t0 to (p1, v1) at t1, with
// v = dp/dt and a = dv/dt, for a task's p_ref, v_ref, a_ref (a CoM crouch, a thrust that
// ends at the take-off velocity). Outside [t0, t1] it continues at its end velocity,
// (p0 + v0 (t - t0), v0, 0) before and (p1 + v1 (t - t1), v1, 0) after, so that v stays
// dp/dt (a held p with v1 != 0 would make a PD on (p, v) fight itself); with zero end
// velocities the ends are simply held. Segments chain by re-setting them (segment(), or
// segment_from() for a move by dp from a start read at a phase's entry by a Sequencer, or
// chain() for a move by dp from where this segment is at the new one's start: p and v
// stay continuous, and nothing is read from a signal).
// With s = (t - t0) / T, T = t1 - t0:
//   p = h00 p0 + h10 T v0 + h01 p1 + h11 T v1,
//   h00 = 2s^3 - 3s^2 + 1, h10 = s^3 - 2s^2 + s, h01 = -2s^3 + 3s^2, h11 = s^3 - s^2.
class HermiteSegment final : public Entity {
public:
  HermiteSegment(Graph& g, std::string name)
      : Entity(g, std::move(name), "HermiteSegment",
               "a cubic from (p0, v0) at t0 to (p1, v1) at t1, with velocity and acceleration; ends held") {
    add_parameter("p0", p0_, "start point", check_all_finite<VectorXd>);
    add_parameter("v0", v0_, "start velocity (empty: 0)", check_all_finite<VectorXd>);
    add_parameter("p1", p1_, "end point", check_all_finite<VectorXd>);
    add_parameter("v1", v1_, "end velocity (empty: 0)", check_all_finite<VectorXd>);
    add_parameter("t0", t0_, "start time [s]", check_finite);
    add_parameter("t1", t1_, "end time [s], > t0", check_finite);
    add_typed_command("segment", "set the whole segment at once: p0, v0, p1, v1 (vectors; v empty = 0), t0, t1 [s]",
                {{"p0", "start point"}, {"v0", "start velocity"}, {"p1", "end point"}, {"v1", "end velocity"},
                 {"t0", "start [s]"}, {"t1", "end [s], > t0"}},
                [this](const VectorXd& p0, const VectorXd& v0, const VectorXd& p1, const VectorXd& v1, double t0,
                       double t1) {
                  // Checked before anything changes: a refused segment keeps the old one.
                  check(p0, v0, p1, v1, t0, t1);
                  p0_ = p0;
                  v0_ = v0;
                  p1_ = p1;
                  v1_ = v1;
                  t0_ = t0;
                  t1_ = t1;
                  touch_parameters();
                });
    // A move by dp from wherever it starts: a Sequencer reads p0 (and v0) from signals at a
    // transition (the crouch from the standing CoM, the thrust from the crouch's end).
    add_typed_command("segment_from", "the segment from (p0, v0) at t0 to (p0 + dp, v1) at t1 (v empty = 0)",
                {{"p0", "start point"}, {"v0", "start velocity"}, {"dp", "the move: the end point is p0 + dp"},
                 {"v1", "end velocity"}, {"t0", "start [s]"}, {"t1", "end [s], > t0"}},
                [this](const VectorXd& p0, const VectorXd& v0, const VectorXd& dp, const VectorXd& v1, double t0,
                       double t1) {
                  if (dp.size() != p0.size())
                    throw Error("sizes differ: p0 " + std::to_string(p0.size()) + ", dp " + std::to_string(dp.size()),
                                this->name(), "give dp the size of p0");
                  if (!dp.allFinite()) throw Error("the move dp must be finite numbers", this->name());
                  // p0 stands in for the end point in the check (same size, finite).
                  check(p0, v0, p0, v1, t0, t1);
                  p0_ = p0;  // copies into buffers of the same size allocate nothing
                  v0_ = v0;
                  p1_ = p0;
                  p1_ += dp;
                  v1_ = v1;
                  t0_ = t0;
                  t1_ = t1;
                  touch_parameters();
                });
    // The next segment from this one's state at t0: what a Sequencer posts to a slower
    // rate group (a thrust after the crouch), with no signal of that group to read.
    add_typed_command("chain", "the next segment: from (p, v) of this one at t0 to p(t0) + dp with v1 at t1 (v1 empty = 0)",
                {{"dp", "the move from p(t0)"}, {"v1", "end velocity"}, {"t0", "start [s]"}, {"t1", "end [s], > t0"}},
                [this](const VectorXd& dp, const VectorXd& v1, double t0, double t1) {
                  check();
                  const Eigen::Index n = p0_.size();
                  if (dp.size() != n || (v1.size() != 0 && v1.size() != n))
                    throw Error("sizes differ: the segment " + std::to_string(n) + ", dp " + std::to_string(dp.size()) +
                                    ", v1 " + std::to_string(v1.size()),
                                this->name(), "give dp the segment's size, and v1 that size or empty");
                  if (!(t1 > t0)) throw Error("t1 must be greater than t0", this->name());
                  if (!(dp.allFinite() && v1.allFinite() && std::isfinite(t0) && std::isfinite(t1)))
                    throw Error("the segment must be finite numbers", this->name(), "give finite moves and times");
                  // Element by element in place: element i of the new segment needs only
                  // element i of the old one (no scratch vector). v0 and v1 are sized
                  // already when they were given (empty ones allocate, once).
                  const HermiteBasis b(t0, t0_, t1_);
                  if (v0_.size() != n) v0_ = VectorXd::Zero(n);
                  if (v1_.size() != n) v1_ = VectorXd::Zero(n);
                  for (Eigen::Index i = 0; i < n; ++i) {
                    double p, v, acc;
                    b.point(p0_[i], v0_[i], p1_[i], v1_[i], p, v, acc);
                    p0_[i] = p;
                    v0_[i] = v;
                    p1_[i] = p + dp[i];
                    v1_[i] = v1.size() ? v1[i] : 0.0;
                  }
                  t0_ = t0;
                  t1_ = t1;
                  touch_parameters();
                });
    // Time only (p, v and a, its outputs, take this too).
    eval_.depends_on({});
    eval_.set_time_dependent(true);
  }

private:
  // The command checks a whole segment before taking it; parameters set one at a time
  // (p0, then p1, ...) are checked where they are used, on the next read.
  void check(const VectorXd& p0, const VectorXd& v0, const VectorXd& p1, const VectorXd& v1, double t0,
             double t1) const {
    const Eigen::Index n = p0.size();
    if (p1.size() != n || (v0.size() != 0 && v0.size() != n) || (v1.size() != 0 && v1.size() != n)) {
      throw Error("sizes differ: p0 " + std::to_string(n) + ", v0 " + std::to_string(v0.size()) + ", p1 " +
                      std::to_string(p1.size()) + ", v1 " + std::to_string(v1.size()),
                  name(), "give p0 and p1 the same size, and v0, v1 that size or empty (or use segment())");
    }
    if (!(t1 > t0)) throw Error("t1 must be greater than t0", name());
    if (!(p0.allFinite() && v0.allFinite() && p1.allFinite() && v1.allFinite() && std::isfinite(t0) && std::isfinite(t1)))
      throw Error("the segment must be finite numbers", name(), "give finite points, velocities and times");
  }
  void check() const { check(p0_, v0_, p1_, v1_, t0_, t1_); }
  // The Hermite basis and its derivatives at one time, for a segment [t0, t1]; point()
  // gives one element's (p, v, a) from its end points and velocities.
  struct HermiteBasis {
    HermiteBasis(double time, double t0, double t1) : time(time), t0(t0), T(t1 - t0) {
      const double s = std::clamp((time - t0) / T, 0.0, 1.0);
      // Beyond an end: the time past it, at which the end velocity carries p on.
      beyond = time < t0 ? time - t0 : (time > t1 ? time - t1 : 0.0);
      inside = time >= t0 && time <= t1;
      const double s2 = s * s, s3 = s2 * s;
      h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
      d00 = (6 * s2 - 6 * s) / T, d10 = 3 * s2 - 4 * s + 1, d01 = (-6 * s2 + 6 * s) / T, d11 = 3 * s2 - 2 * s;
      e00 = (12 * s - 6) / (T * T), e10 = (6 * s - 4) / T, e01 = (-12 * s + 6) / (T * T), e11 = (6 * s - 2) / T;
    }
    void point(double p0, double v0, double p1, double v1, double& p, double& v, double& acc) const {
      p = h00 * p0 + h10 * T * v0 + h01 * p1 + h11 * T * v1 + beyond * (time < t0 ? v0 : v1);
      v = d00 * p0 + d10 * v0 + d01 * p1 + d11 * v1;
      acc = inside ? e00 * p0 + e10 * v0 + e01 * p1 + e11 * v1 : 0.0;
    }
    double time, t0, T, beyond;
    bool inside;
    double h00, h10, h01, h11, d00, d10, d01, d11, e00, e10, e01, e11;
  };
  // Writes p, v, a at tick t (all three outputs are computed together).
  void evaluate(Tick t, VectorXd& p, VectorXd& v, VectorXd& acc) const {
    check();
    const Eigen::Index n = p0_.size();
    const HermiteBasis b(static_cast<double>(t) * graph().dt(), t0_, t1_);
    p.resize(n);  // no-op once the size is settled
    v.resize(n);
    acc.resize(n);
    for (Eigen::Index i = 0; i < n; ++i)
      b.point(p0_[i], v0_.size() ? v0_[i] : 0.0, p1_[i], v1_.size() ? v1_[i] : 0.0, p[i], v[i], acc[i]);
  }
  VectorXd p0_ = VectorXd::Zero(1), v0_, p1_ = VectorXd::Zero(1), v1_;
  double t0_ = 0.0, t1_ = 1.0;
  VectorXd p_value_, v_value_, a_value_;
  // One evaluation per tick computes all three outputs (a task reads p, v and a).
  Output<std::int64_t>& eval_ = add_shared_computation("evaluate", "computes the outputs (count)", [this](Tick t) {
    evaluate(t, p_value_, v_value_, a_value_);
  });
  Output<VectorXd>& p_ = add_output_of(eval_, "p", "position", p_value_);
  Output<VectorXd>& v_ = add_output_of(eval_, "v", "velocity dp/dt", v_value_);
  Output<VectorXd>& a_ = add_output_of(eval_, "a", "acceleration dv/dt (0 outside the segment)", a_value_);
};

}  // namespace

void register_generators(EntityFactory& factory) {
  factory.add<Step>("Step", "step of time");
  factory.add<PulseTrain>("PulseTrain", "pulse train of time");
  factory.add<Polynomial>("Polynomial", "polynomial segment of time");
  factory.add<Sine>("Sine", "sine of time");
  factory.add<HermiteSegment>("HermiteSegment", "cubic Hermite segment of vectors, with velocity and acceleration");
}

}  // namespace sotvsa::std_entities
