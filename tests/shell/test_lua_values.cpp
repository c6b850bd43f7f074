// The conversion between Lua values and kernel Values (kernel/shell/lua_values.hpp), on a
// bare lua_State: what fuzz_lua_values found, kept as specifications.
#include "lua_values.hpp"

#include "sotvsa/kernel/error.hpp"

#include <gtest/gtest.h>

#include <lua.hpp>

#include <string>

using namespace sotvsa;

namespace {
struct LuaState {
  lua_State* L = luaL_newstate();
  ~LuaState() { lua_close(L); }
};
}  // namespace

// Found by fuzz_lua_values: a string argument was cut at its first NUL byte ("a\0b"
// reached the kernel as "a"), and a string Value came back to Lua cut the same way.
TEST(LuaValues, AStringKeepsItsNulBytesBothWays) {
  LuaState s;
  const std::string bytes("a\0b", 3);
  lua_pushlstring(s.L, bytes.data(), bytes.size());
  const Value v = lua::to_value(s.L, -1, "name");
  ASSERT_EQ(type_of(v), ValueType::String);
  EXPECT_EQ(std::get<std::string>(v), bytes);

  lua::push_value(s.L, Value(bytes));
  std::size_t length = 0;
  const char* back = lua_tolstring(s.L, -1, &length);
  EXPECT_EQ(std::string(back, length), bytes);
}

TEST(LuaValues, ARaggedMatrixIsRefusedNamingTheRowAndBothLengths) {
  LuaState s;
  ASSERT_EQ(luaL_dostring(s.L, "return {{1, 2}, {3}}"), LUA_OK);
  try {
    lua::to_value(s.L, -1, "K");
    FAIL() << "accepted a ragged matrix";
  } catch (const Error& e) {
    EXPECT_EQ(e.what_part(), "K: matrix row 2 has 1 elements, row 1 has 2");
  }
}
