#include "lua_values.hpp"

#include "lua_guard.hpp"
#include "sotvsa/kernel/error.hpp"

#include <lua.hpp>

#include <cmath>
#include <cstdio>
#include <vector>

namespace sotvsa::lua {

const char* lua_type_word(lua_State* L, int index) { return lua_typename(L, lua_type(L, index)); }

namespace {

bool read_number_array(lua_State* L, int index, std::vector<double>& out) {
  const lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, index));
  out.resize(static_cast<std::size_t>(n));
  for (lua_Integer i = 1; i <= n; ++i) {
    lua_rawgeti(L, index, i);
    const bool ok = lua_type(L, -1) == LUA_TNUMBER;
    if (ok) out[static_cast<std::size_t>(i - 1)] = lua_tonumber(L, -1);
    lua_pop(L, 1);
    if (!ok) return false;
  }
  return true;
}

int tostring_value(lua_State* L) {
  // A vector/matrix table: rebuild the Value and print it.
  Value v = to_value(L, 1, "value");
  lua_pushstring(L, to_string(v).c_str());
  return 1;
}

void set_printable(lua_State* L) {
  if (luaL_newmetatable(L, "sotvsa.array")) {
    lua_pushcfunction(L, guarded<tostring_value>);
    lua_setfield(L, -2, "__tostring");
  }
  lua_setmetatable(L, -2);
}

}  // namespace

Value to_value(lua_State* L, int index, const char* what) {
  index = lua_absindex(L, index);
  switch (lua_type(L, index)) {
    case LUA_TNUMBER:
      if (lua_isinteger(L, index)) return Value(static_cast<std::int64_t>(lua_tointeger(L, index)));
      return Value(lua_tonumber(L, index));
    case LUA_TBOOLEAN: return Value(static_cast<bool>(lua_toboolean(L, index)));
    case LUA_TSTRING: {  // with its length: a Lua string may hold NUL bytes
      std::size_t length = 0;
      const char* s = lua_tolstring(L, index, &length);
      return Value(std::string(s, length));
    }
    case LUA_TTABLE: {
      const lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, index));
      if (n == 0) return Value(Eigen::VectorXd(0));
      lua_rawgeti(L, index, 1);
      const bool rows = lua_type(L, -1) == LUA_TTABLE;
      lua_pop(L, 1);
      if (!rows) {
        std::vector<double> xs;
        if (!read_number_array(L, index, xs))
          throw Error(std::string(what) + ": a vector must be a table of numbers, e.g. {1, 2, 3}");
        return Value(Eigen::VectorXd(Eigen::Map<Eigen::VectorXd>(xs.data(), static_cast<Eigen::Index>(xs.size()))));
      }
      Eigen::MatrixXd m;
      std::vector<double> row;
      for (lua_Integer i = 1; i <= n; ++i) {
        lua_rawgeti(L, index, i);
        const bool ok = lua_type(L, -1) == LUA_TTABLE && read_number_array(L, lua_gettop(L), row);
        lua_pop(L, 1);
        if (!ok) throw Error(std::string(what) + ": a matrix must be a table of rows of numbers, e.g. {{1, 0}, {0, 1}}");
        if (i == 1) m.resize(n, static_cast<Eigen::Index>(row.size()));
        if (static_cast<Eigen::Index>(row.size()) != m.cols())
          throw Error(std::string(what) + ": matrix row " + std::to_string(i) + " has " + std::to_string(row.size()) +
                      " elements, row 1 has " + std::to_string(m.cols()));
        for (std::size_t j = 0; j < row.size(); ++j) m(i - 1, static_cast<Eigen::Index>(j)) = row[j];
      }
      return Value(m);
    }
    default:
      throw Error(std::string(what) + ": expected a number, boolean, string or table, got a " + lua_type_word(L, index));
  }
}

void push_value(lua_State* L, const Value& value) {
  switch (type_of(value)) {
    case ValueType::Double: lua_pushnumber(L, std::get<double>(value)); break;
    case ValueType::Int: lua_pushinteger(L, static_cast<lua_Integer>(std::get<std::int64_t>(value))); break;
    case ValueType::Bool: lua_pushboolean(L, std::get<bool>(value)); break;
    case ValueType::String: {
      const auto& s = std::get<std::string>(value);
      lua_pushlstring(L, s.data(), s.size());
      break;
    }
    case ValueType::Vector: {
      const auto& v = std::get<Eigen::VectorXd>(value);
      lua_createtable(L, static_cast<int>(v.size()), 0);
      for (Eigen::Index i = 0; i < v.size(); ++i) {
        lua_pushnumber(L, v[i]);
        lua_seti(L, -2, i + 1);
      }
      set_printable(L);
      break;
    }
    case ValueType::Matrix: {
      const auto& m = std::get<Eigen::MatrixXd>(value);
      lua_createtable(L, static_cast<int>(m.rows()), 0);
      for (Eigen::Index i = 0; i < m.rows(); ++i) {
        lua_createtable(L, static_cast<int>(m.cols()), 0);
        for (Eigen::Index j = 0; j < m.cols(); ++j) {
          lua_pushnumber(L, m(i, j));
          lua_seti(L, -2, j + 1);
        }
        lua_seti(L, -2, i + 1);
      }
      set_printable(L);
      break;
    }
  }
}

namespace {
std::string number_literal(double d) {
  if (std::isnan(d)) return "0/0";
  if (std::isinf(d)) return d > 0 ? "math.huge" : "-math.huge";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", d);
  std::string s = buf;
  // a double stays a double in Lua (3.0, not the integer 3)
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string string_literal(const std::string& text) {
  std::string s = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') s += '\\';
    if (c == '\n') s += "\\n";
    else if (static_cast<unsigned char>(c) < 32) {
      char code[8];
      std::snprintf(code, sizeof code, "\\%03u", static_cast<unsigned>(static_cast<unsigned char>(c)));
      s += code;  // three digits: a digit after it is not read as part of the escape
    } else {
      s += c;
    }
  }
  return s + "\"";
}

// A table constructor of n items, `{item(0), item(1), ...}`.
template <class Item>
std::string table_literal(Eigen::Index n, Item item) {
  std::string s = "{";
  for (Eigen::Index i = 0; i < n; ++i) s += (i ? ", " : "") + item(i);
  return s + "}";
}
}  // namespace

std::string lua_literal(const Value& value) {
  switch (type_of(value)) {
    case ValueType::Double: return number_literal(std::get<double>(value));
    case ValueType::Int: return std::to_string(std::get<std::int64_t>(value));
    case ValueType::Bool: return std::get<bool>(value) ? "true" : "false";
    case ValueType::String: return string_literal(std::get<std::string>(value));
    case ValueType::Vector: {
      const auto& v = std::get<Eigen::VectorXd>(value);
      return table_literal(v.size(), [&](Eigen::Index i) { return number_literal(v[i]); });
    }
    case ValueType::Matrix: {  // row by row, as a Lua script writes a matrix
      const auto& m = std::get<Eigen::MatrixXd>(value);
      return table_literal(m.rows(), [&](Eigen::Index i) {
        return table_literal(m.cols(), [&](Eigen::Index j) { return number_literal(m(i, j)); });
      });
    }
  }
  return "nil";
}

}  // namespace sotvsa::lua
