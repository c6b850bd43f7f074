// Reference generators of time: Step, PulseTrain, Polynomial (segment), Sine.
// Each output is time-dependent, a vector of `size` equal elements:
//   out(t) = offset + amplitude * shape(t * dt)
#include "std_entities.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/error.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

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
    add_parameter("offset", offset_, "value added to the shape");
    add_parameter("amplitude", amplitude_, "scale of the shape");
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
    add_parameter("start", start_, "time of the step [s]");
  }

private:
  double shape(double s) const override { return s >= start_ ? 1.0 : 0.0; }
  double start_ = 0.0;
};

class PulseTrain final : public Generator {
public:
  PulseTrain(Graph& g, std::string name)
      : Generator(g, std::move(name), "PulseTrain", "1 during the first `duty` fraction of each `period`, from `start`") {
    add_parameter("start", start_, "time of the first pulse [s]");
    add_parameter("period", period_, "pulse period [s]", [](const double& p) {
      if (!(p > 0)) throw Error("period must be > 0 s", "PulseTrain.period");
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
    add_parameter("coefficients", coefficients_, "c[0], c[1], ... (ascending powers of s - start)");
    add_parameter("start", start_, "start of the segment [s]");
    add_parameter("stop", stop_, "end of the segment [s]");
    add_command("cubic", "set a smooth cubic from `from` to `to` over [t0, t1] with zero end slopes",
                {{"from", ValueType::Double, "value at t0"},
                 {"to", ValueType::Double, "value at t1"},
                 {"t0", ValueType::Double, "start [s]"},
                 {"t1", ValueType::Double, "end [s], > t0"}},
                [this](const std::vector<Value>& a) -> std::optional<Value> {
                  const double from = std::get<double>(a[0]), to = std::get<double>(a[1]);
                  const double t0 = std::get<double>(a[2]), t1 = std::get<double>(a[3]);
                  if (!(t1 > t0)) throw Error("t1 must be greater than t0", this->name() + ":cubic");
                  const double T = t1 - t0, d = to - from;
                  coefficients_.resize(4);
                  coefficients_ << from, 0.0, 3.0 * d / (T * T), -2.0 * d / (T * T * T);
                  start_ = t0;
                  stop_ = t1;
                  touch_parameters();
                  return std::nullopt;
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
    add_parameter("frequency", frequency_, "[Hz]");
    add_parameter("phase", phase_, "[rad]");
  }

private:
  double shape(double s) const override { return std::sin(2.0 * std::numbers::pi * frequency_ * s + phase_); }
  double frequency_ = 1.0, phase_ = 0.0;
};

}  // namespace

void register_generators(EntityFactory& factory) {
  factory.add<Step>("Step", "step of time");
  factory.add<PulseTrain>("PulseTrain", "pulse train of time");
  factory.add<Polynomial>("Polynomial", "polynomial segment of time");
  factory.add<Sine>("Sine", "sine of time");
}

}  // namespace sotvsa::std_entities
