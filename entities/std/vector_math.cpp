// Pure vector functions of their inputs: Constant, Sum, Gain, Selection, Concatenation,
// and RowStack, its matrix counterpart (stacked Jacobians).
// None is time-dependent: when nothing upstream changes, a tick costs a check.
#include "std_entities.hpp"

#include "finite.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/error.hpp"

#include <utility>

namespace sotvsa::std_entities {
namespace {

using Eigen::VectorXd;

// The values of inputs a and b at tick t, which must have the same size.
std::pair<const VectorXd&, const VectorXd&> same_size(Input<VectorXd>& a, Input<VectorXd>& b, Tick t) {
  const VectorXd& va = a(t);
  const VectorXd& vb = b(t);
  if (va.size() != vb.size())
    throw Error("sizes differ: " + a.path() + " has " + std::to_string(va.size()) + " elements, " + b.path() +
                    " has " + std::to_string(vb.size()),
                a.entity().name(), "plug vectors of the same size (set the entity's size parameter to catch it when plugging)");
  return {va, vb};
}

// Entities whose signals share one vector size: `size` (-1: any) is checked when plugging.
class SizedEntity : public Entity {
protected:
  SizedEntity(Graph& g, std::string name, std::string cls, std::string doc) : Entity(g, std::move(name), std::move(cls), std::move(doc)) {
    add_parameter("size", size_, "vector size of the inputs and output, checked when plugging (-1: any)",
                  [](const std::int64_t& n) {
                    if (n < -1) throw Error("size must be -1 (any) or >= 0", "size");
                  },
                  [this] { apply_size(); });
  }
  virtual void apply_size() {
    for (const auto& s : signals()) s->set_shape({size_ < 0 ? -1 : size_, size_ < 0 ? -1 : 1});
  }
  std::int64_t size_ = -1;
};

class Constant final : public Entity {
public:
  Constant(Graph& g, std::string name) : Entity(g, std::move(name), "Constant", "a constant vector") {
    add_parameter("value", value_, "the vector", {}, [this] { out_.set_shape({value_.size(), 1}); });
    out_.depends_on({});
    out_.set_shape({1, 1});
  }

private:
  VectorXd value_ = VectorXd::Zero(1);
  Output<VectorXd>& out_ = add_output<VectorXd>("out", "the value", [this](VectorXd& out, Tick) { out = value_; });
};

class Sum final : public SizedEntity {
public:
  Sum(Graph& g, std::string name) : SizedEntity(g, std::move(name), "Sum", "out = a + b (or a - b with sign = -1)") {
    add_parameter("sign", sign_, "coefficient of b: out = a + sign * b", check_finite);
  }

private:
  double sign_ = 1.0;
  Input<VectorXd>& a_ = add_input<VectorXd>("a", "first term");
  Input<VectorXd>& b_ = add_input<VectorXd>("b", "second term");
  Output<VectorXd>& out_ = add_output<VectorXd>("out", "a + sign * b", [this](VectorXd& out, Tick t) {
    const auto [a, b] = same_size(a_, b_, t);
    out = a + sign_ * b;
  });
};

// out = b while `use_b`, else a: a fallback chosen by a flag. Both are read every tick,
// so that a size mismatch is an error at the first tick, not when the fallback is needed.
class Select final : public SizedEntity {
public:
  Select(Graph& g, std::string name) : SizedEntity(g, std::move(name), "Select", "out = use_b ? b : a") {
    use_b_.set_default(false);
  }

private:
  void apply_size() override {  // the vectors only, not the flag
    for (SignalBase* v : std::initializer_list<SignalBase*>{&a_, &b_, &out_})
      v->set_shape({size_ < 0 ? -1 : size_, size_ < 0 ? -1 : 1});
  }
  Input<bool>& use_b_ = add_input<bool>("use_b", "true: out = b (default false)");
  Input<VectorXd>& a_ = add_input<VectorXd>("a", "the value while use_b is false");
  Input<VectorXd>& b_ = add_input<VectorXd>("b", "the value while use_b is true (the fallback)");
  Output<VectorXd>& out_ = add_output<VectorXd>("out", "use_b ? b : a", [this](VectorXd& out, Tick t) {
    const auto [a, b] = same_size(a_, b_, t);
    out = use_b_(t) ? b : a;
  });
};

class Gain final : public Entity {
public:
  Gain(Graph& g, std::string name) : Entity(g, std::move(name), "Gain", "out = k * u, or matrix * u when a matrix is set") {
    add_parameter("k", k_, "scalar gain (used while no matrix is set)", check_finite);
    add_parameter("matrix", matrix_, "matrix gain (0x0: use k)", check_all_finite<Eigen::MatrixXd>, [this] {
      if (matrix_.size() == 0) return;
      u_.set_shape({matrix_.cols(), 1});
      out_.set_shape({matrix_.rows(), 1});
    });
  }

private:
  double k_ = 1.0;
  Eigen::MatrixXd matrix_;
  Input<VectorXd>& u_ = add_input<VectorXd>("u", "input");
  Output<VectorXd>& out_ = add_output<VectorXd>("out", "k * u or matrix * u", [this](VectorXd& out, Tick t) {
    const VectorXd& u = u_(t);
    if (matrix_.size() == 0) {
      out = k_ * u;
      return;
    }
    if (u.size() != matrix_.cols())
      throw Error("gain matrix has " + std::to_string(matrix_.cols()) + " columns but " + u_.path() + " has " +
                      std::to_string(u.size()) + " elements",
                  name(), "set a matrix whose column count is the input size");
    out.noalias() = matrix_ * u;
  });
};

class Selection final : public Entity {
public:
  Selection(Graph& g, std::string name)
      : Entity(g, std::move(name), "Selection", "out = u[start .. start + length - 1] (0-based)") {
    add_parameter("start", start_, "first element (0-based)", [](const std::int64_t& s) {
      if (s < 0) throw Error("start must be >= 0", "Selection.start");
    });
    add_parameter("length", length_, "number of elements", [](const std::int64_t& n) {
      if (n < 0) throw Error("length must be >= 0", "Selection.length");
    }, [this] { out_.set_shape({length_, 1}); });
    out_.set_shape({length_, 1});
  }

private:
  std::int64_t start_ = 0, length_ = 1;
  Input<VectorXd>& u_ = add_input<VectorXd>("u", "input vector");
  Output<VectorXd>& out_ = add_output<VectorXd>("out", "the selected elements", [this](VectorXd& out, Tick t) {
    const VectorXd& u = u_(t);
    if (start_ + length_ > u.size())
      throw Error("cannot select elements " + std::to_string(start_) + ".." + std::to_string(start_ + length_ - 1) +
                      " of " + u_.path() + ", which has " + std::to_string(u.size()),
                  name(), "lower start or length");
    out = u.segment(start_, length_);
  });
};

class Concatenation final : public Entity {
public:
  Concatenation(Graph& g, std::string name) : Entity(g, std::move(name), "Concatenation", "out = [a; b]") {}

private:
  Input<VectorXd>& a_ = add_input<VectorXd>("a", "upper part");
  Input<VectorXd>& b_ = add_input<VectorXd>("b", "lower part");
  Output<VectorXd>& out_ = add_output<VectorXd>("out", "[a; b]", [this](VectorXd& out, Tick t) {
    const VectorXd& a = a_(t);
    const VectorXd& b = b_(t);
    out.resize(a.size() + b.size());  // no-op once the sizes are settled
    out << a, b;
  });
};

// [A; B] for matrices with the same number of columns: stacked Jacobians (two soles as
// one support, SotTorqueSolver-style, for entities that take one matrix).
class RowStack final : public Entity {
public:
  RowStack(Graph& g, std::string name) : Entity(g, std::move(name), "RowStack", "out = [a; b] (matrices, same columns)") {}

private:
  Input<Eigen::MatrixXd>& a_ = add_input<Eigen::MatrixXd>("a", "upper rows");
  Input<Eigen::MatrixXd>& b_ = add_input<Eigen::MatrixXd>("b", "lower rows");
  Output<Eigen::MatrixXd>& out_ = add_output<Eigen::MatrixXd>("out", "[a; b]", [this](Eigen::MatrixXd& out, Tick t) {
    const Eigen::MatrixXd& a = a_(t);
    const Eigen::MatrixXd& b = b_(t);
    if (a.cols() != b.cols()) {
      throw Error("column counts differ: " + a_.path() + " is " + std::to_string(a.rows()) + " x " +
                      std::to_string(a.cols()) + ", " + b_.path() + " is " + std::to_string(b.rows()) + " x " +
                      std::to_string(b.cols()),
                  name(), "stack matrices with the same number of columns");
    }
    out.resize(a.rows() + b.rows(), a.cols());  // no-op once the sizes are settled
    out << a, b;
  });
};

}  // namespace

void register_vector_math(EntityFactory& factory) {
  factory.add<Constant>("Constant", "a constant vector (parameter value)");
  factory.add<Sum>("Sum", "out = a + sign * b");
  factory.add<Select>("Select", "out = use_b ? b : a");
  factory.add<Gain>("Gain", "out = k * u or matrix * u");
  factory.add<Selection>("Selection", "out = a segment of u");
  factory.add<Concatenation>("Concatenation", "out = [a; b]");
  factory.add<RowStack>("RowStack", "out = [a; b] for matrices with the same columns");
}

}  // namespace sotvsa::std_entities
