// The value types a signal, a parameter or a command argument can carry, and the one
// place that names them, shows them and checks their sizes.
//
// Signals are typed statically (Output<Eigen::VectorXd>); the dynamic `Value` is for the
// edges of the kernel only: the shell, commands, parameters, the tracer and streaming.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <variant>

namespace sotvsa {

using Tick = std::int64_t;  // integer time at the graph's base rate

enum class ValueType { Double, Int, Bool, Vector, Matrix, String };

using Value = std::variant<double, std::int64_t, bool, Eigen::VectorXd, Eigen::MatrixXd, std::string>;

template <class T> struct TypeOf;
template <> struct TypeOf<double> { static constexpr ValueType value = ValueType::Double; };
template <> struct TypeOf<std::int64_t> { static constexpr ValueType value = ValueType::Int; };
template <> struct TypeOf<bool> { static constexpr ValueType value = ValueType::Bool; };
template <> struct TypeOf<Eigen::VectorXd> { static constexpr ValueType value = ValueType::Vector; };
template <> struct TypeOf<Eigen::MatrixXd> { static constexpr ValueType value = ValueType::Matrix; };
template <> struct TypeOf<std::string> { static constexpr ValueType value = ValueType::String; };

// "double", "int", "bool", "vector", "matrix", "string".
const char* type_name(ValueType type);
// "a double", "an int": for messages.
std::string a_type(ValueType type);
ValueType type_of(const Value& value);

// A shape is what the size checks compare: rows x cols, -1 where not fixed.
struct Shape {
  Eigen::Index rows = -1;
  Eigen::Index cols = -1;
  bool known() const { return rows >= 0; }
  bool operator==(const Shape&) const = default;
};
Shape shape_of(const Value& value);
template <class T> Shape shape_of_value(const T&) { return {1, 1}; }
inline Shape shape_of_value(const Eigen::VectorXd& v) { return {v.size(), 1}; }
inline Shape shape_of_value(const Eigen::MatrixXd& m) { return {m.rows(), m.cols()}; }
inline Shape shape_of_value(const std::string&) { return {}; }

// "vector[36]", "matrix[6x38]", "double", "vector" (size not fixed).
std::string describe(ValueType type, Shape shape);

// A short human-readable rendering: "0.5", "[1, 2, 3]", "[[1, 0], [0, 1]]".
std::string to_string(const Value& value);

// Number of doubles a value flattens to (tracer rows, LCM messages).
Eigen::Index flat_size(const Value& value);

}  // namespace sotvsa
