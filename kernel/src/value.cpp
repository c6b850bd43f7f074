#include "sotvsa/kernel/value.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace sotvsa {

const char* type_name(ValueType type) {
  switch (type) {
    case ValueType::Double: return "double";
    case ValueType::Int: return "int";
    case ValueType::Bool: return "bool";
    case ValueType::Vector: return "vector";
    case ValueType::Matrix: return "matrix";
    case ValueType::String: return "string";
  }
  return "?";
}

std::string a_type(ValueType type) {
  return std::string(type == ValueType::Int ? "an " : "a ") + type_name(type);
}

ValueType type_of(const Value& value) {
  return std::visit([](const auto& v) { return TypeOf<std::decay_t<decltype(v)>>::value; }, value);
}

Shape shape_of(const Value& value) {
  return std::visit([](const auto& v) { return shape_of_value(v); }, value);
}

std::string describe(ValueType type, Shape shape) {
  std::string s = type_name(type);
  if (!shape.known()) return s;
  if (type == ValueType::Vector) s += "[" + std::to_string(shape.rows) + "]";
  if (type == ValueType::Matrix) s += "[" + std::to_string(shape.rows) + "x" + std::to_string(shape.cols) + "]";
  return s;
}

namespace {
std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}
}  // namespace

std::string to_string(const Value& value) {
  struct Visitor {
    std::string operator()(double v) const { return number(v); }
    std::string operator()(std::int64_t v) const { return std::to_string(v); }
    std::string operator()(bool v) const { return v ? "true" : "false"; }
    std::string operator()(const std::string& v) const { return "\"" + v + "\""; }
    std::string operator()(const Eigen::VectorXd& v) const {
      std::string s = "[";
      for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + number(v[i]);
      return s + "]";
    }
    std::string operator()(const Eigen::MatrixXd& m) const {
      std::string s = "[";
      for (Eigen::Index i = 0; i < m.rows(); ++i) {
        s += i ? ", [" : "[";
        for (Eigen::Index j = 0; j < m.cols(); ++j) s += (j ? ", " : "") + number(m(i, j));
        s += "]";
      }
      return s + "]";
    }
  };
  return std::visit(Visitor{}, value);
}

Eigen::Index flat_size(const Value& value) {
  if (const auto* v = std::get_if<Eigen::VectorXd>(&value)) return v->size();
  if (const auto* m = std::get_if<Eigen::MatrixXd>(&value)) return m->size();
  if (std::holds_alternative<std::string>(value)) return 0;
  return 1;
}

namespace detail {

bool convert_value(const Value& from, ValueType to, Value& out) {
  const ValueType have = type_of(from);
  if (have == to) {
    out = from;
    return true;
  }
  switch (to) {
    case ValueType::Double:
      if (have == ValueType::Int) {
        out = static_cast<double>(std::get<std::int64_t>(from));
        return true;
      }
      return false;
    case ValueType::Int:
      if (have == ValueType::Double) {
        const double d = std::get<double>(from);
        // Within +-2^62: a larger double has no exact int64 (the cast would be undefined).
        if (std::isfinite(d) && d == std::floor(d) && std::abs(d) <= 4611686018427387904.0) {
          out = static_cast<std::int64_t>(d);
          return true;
        }
      }
      return false;
    case ValueType::Vector:
      if (have == ValueType::Double || have == ValueType::Int) {
        Eigen::VectorXd v(1);
        v[0] = have == ValueType::Double ? std::get<double>(from) : static_cast<double>(std::get<std::int64_t>(from));
        out = v;
        return true;
      }
      if (have == ValueType::Matrix && std::get<Eigen::MatrixXd>(from).cols() == 1) {
        out = Eigen::VectorXd(std::get<Eigen::MatrixXd>(from).col(0));
        return true;
      }
      return false;
    case ValueType::Matrix:
      if (have == ValueType::Vector) {
        out = Eigen::MatrixXd(std::get<Eigen::VectorXd>(from));
        return true;
      }
      return false;
    default: return false;
  }
}

}  // namespace detail
}  // namespace sotvsa
