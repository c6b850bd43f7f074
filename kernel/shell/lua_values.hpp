// Conversions between Lua values and kernel Values. Numbers, booleans and strings map
// directly; a flat table of numbers is a vector; a table of equal-length rows a matrix.
// Vectors and matrices come back as tables with a __tostring that prints them.
#pragma once

#include "sotvsa/kernel/value.hpp"

#include <string>

struct lua_State;

namespace sotvsa::lua {

// Throws sotvsa::Error saying what was wrong with argument `index` (1-based).
Value to_value(lua_State* L, int index, const char* what);
void push_value(lua_State* L, const Value& value);
// The value as Lua source that to_value() reads back to the same value, bit for bit
// (doubles with 17 digits; inf as math.huge, NaN as 0/0), for save().
std::string lua_literal(const Value& value);
// "number", "table", ... for messages
const char* lua_type_word(lua_State* L, int index);

}  // namespace sotvsa::lua
