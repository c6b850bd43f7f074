// Small entities for the kernel tests and benchmarks. Each counts how often its compute
// function ran, which is what the laziness tests assert on.
#pragma once

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/error.hpp"
#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include "error_of.hpp"  // error_of: the message of the Error a call throws

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace sotvsa::test {

// A time-dependent source: out(t) = scale * t (a clock; recomputes at every new tick).
class TickSource final : public Entity {
public:
  TickSource(Graph& g, std::string name) : Entity(g, std::move(name), "TickSource", "out = scale * t") {
    add_parameter("scale", scale, "factor");
    out.depends_on({});
    out.set_time_dependent(true);
  }
  double scale = 1.0;
  int computes = 0;
  Output<double>& out = add_output<double>("out", "scale * t", [this](double& y, Tick t) {
    ++computes;
    y = scale * static_cast<double>(t);
  });
};

// A pure function of one input: out = gain * u. `order` (if set) records when it ran.
class Scale final : public Entity {
public:
  Scale(Graph& g, std::string name) : Entity(g, std::move(name), "Scale", "out = gain * u") {
    add_parameter("gain", gain, "factor", [](const double& k) {
      if (!(k > -1e6 && k < 1e6)) throw Error("gain must be within (-1e6, 1e6)");
    });
  }
  double gain = 1.0;
  int computes = 0;
  int* order_counter = nullptr;  // shared counter: order = ++*order_counter at each compute
  int order = 0;
  double spin_us = 0.0;  // busy-wait this long in compute (profiling tests)
  Input<double>& u = add_input<double>("u", "input");
  Output<double>& out = add_output<double>("out", "gain * u", [this](double& y, Tick t) {
    ++computes;
    if (order_counter) order = ++*order_counter;
    if (spin_us > 0) {
      const auto until = std::chrono::steady_clock::now() + std::chrono::nanoseconds(static_cast<long>(spin_us * 1e3));
      while (std::chrono::steady_clock::now() < until) {
      }
    }
    y = gain * u(t);
  });
};

// A pure function of two inputs: out = a + b (the lattice node).
class Add final : public Entity {
public:
  Add(Graph& g, std::string name) : Entity(g, std::move(name), "Add", "out = a + b") {}
  int computes = 0;
  Input<double>& a = add_input<double>("a", "first term");
  Input<double>& b = add_input<double>("b", "second term");
  Output<double>& out = add_output<double>("out", "a + b", [this](double& y, Tick t) {
    ++computes;
    y = a(t) + b(t);
  });
};

// A vector pass-through: out = u (shapes set by the tests).
class VecPass final : public Entity {
public:
  VecPass(Graph& g, std::string name) : Entity(g, std::move(name), "VecPass", "out = u") {}
  int computes = 0;
  Input<Eigen::VectorXd>& u = add_input<Eigen::VectorXd>("u", "input");
  Output<Eigen::VectorXd>& out = add_output<Eigen::VectorXd>("out", "u", [this](Eigen::VectorXd& y, Tick t) {
    ++computes;
    y = u(t);
  });
};

// A time-dependent vector source: out(t) = [t, 2t, ..., n t] (n = size, 1 by default).
class VecClock final : public Entity {
public:
  VecClock(Graph& g, std::string name, Eigen::Index n = 1) : Entity(g, std::move(name), "VecClock", "out = t [1..n]") {
    n_ = n;
    out.depends_on({});
    out.set_time_dependent(true);
    out.set_shape({n, 1});
  }
  Eigen::Index n_ = 1;
  Output<Eigen::VectorXd>& out = add_output<Eigen::VectorXd>("out", "t * [1..n]", [this](Eigen::VectorXd& y, Tick t) {
    y.resize(n_);
    for (Eigen::Index i = 0; i < n_; ++i) y[i] = static_cast<double>((i + 1) * t);
  });
};

// A TickSource "src" feeding a Scale `name` (out = gain * t), the stage held every `period`
// ticks if period > 0: the smallest graph with a time-dependent source and a pure stage.
struct ClockedStage {
  TickSource& src;
  Scale& stage;
};
inline ClockedStage clocked_scale(Graph& g, const std::string& name, Tick period = 0) {
  auto& src = g.add<TickSource>("src");
  auto& stage = g.add<Scale>(name);
  if (period > 0) stage.out.set_period(period);
  g.plug(src.out, stage.u);
  return {src, stage};
}

// A TickSource "src" that is the graph's sink: the smallest graph a run ticks.
inline TickSource& ticking_source(Graph& g) {
  auto& src = g.add<TickSource>("src");
  g.add_sink(src.out);
  return src;
}

// A Scale `name` of a constant input `value`: a pure source (it computes once, then only
// when told of a change).
inline Scale& constant_scale(Graph& g, const std::string& name, double value) {
  auto& stage = g.add<Scale>(name);
  stage.u.set_constant(value);
  return stage;
}

// A Scale `name` fed by `from` (a stage downstream of another).
inline Scale& fed_scale(Graph& g, const std::string& name, OutputBase& from) {
  auto& stage = g.add<Scale>(name);
  g.plug(from, stage.u);
  return stage;
}

// The diamond lattice: `layers` layers of 2 Add nodes "n<layer>_<k>", each summing both
// nodes of the layer before; layer 0 sums the sources a and b. Its nodes, layer by layer.
inline std::vector<std::array<Add*, 2>> add_lattice(Graph& g, OutputBase& a, OutputBase& b, int layers) {
  std::vector<std::array<Add*, 2>> node(static_cast<std::size_t>(layers));
  OutputBase* prev[2] = {&a, &b};
  for (auto& layer : node) {
    for (int k = 0; k < 2; ++k) {
      layer[k] = &g.add<Add>("n" + std::to_string(&layer - node.data()) + "_" + std::to_string(k));
      g.plug(*prev[0], layer[k]->a);
      g.plug(*prev[1], layer[k]->b);
    }
    prev[0] = &layer[0]->out;
    prev[1] = &layer[1]->out;
  }
  return node;
}

// Typed access to a signal of an entity created by class name (from a plugin).
template <class T>
Output<T>& output(Graph& g, const std::string& path) {
  SignalBase& s = g.signal(path);
  if (s.is_input() || s.type() != TypeOf<T>::value) throw Error(path + " is not an output of the asked type");
  return static_cast<Output<T>&>(s);
}
inline const Eigen::VectorXd& vec(Graph& g, const std::string& path, Tick t) {
  return output<Eigen::VectorXd>(g, path)(t);
}

// An entity of class `cls` (from a plugin) with its parameters set in the order given, as
// the shell's new(cls, name, {...}) makes one.
inline Entity& create_configured(Graph& g, const std::string& cls, const std::string& name,
                                 std::initializer_list<std::pair<const char*, Value>> parameters) {
  Entity& e = g.create(cls, name);
  for (const auto& [parameter, value] : parameters) e.set_parameter(parameter, value);
  return e;
}

inline void load_std() { PluginLoader::instance().load("std"); }

}  // namespace sotvsa::test
