// Lua is built as C: a Lua error is a longjmp, and a C++ exception must never cross a
// Lua frame. Every C function given to Lua is wrapped by `guarded`, which turns a C++
// exception into a Lua error carrying the caller's file:line, after the exception and
// every C++ object of the call are gone.
#pragma once

#include <lua.hpp>

#include <exception>
#include <string>

namespace sotvsa::lua {

inline void push_error_message(lua_State* L, const char* message) {
  luaL_where(L, 1);  // "file.lua:12: " of the calling Lua code
  lua_pushstring(L, message);
  lua_concat(L, 2);
}

// t[key] without metamethods: reading a user's table never runs (raising) Lua code while
// C++ objects are alive. Pushes the value.
inline void raw_field(lua_State* L, int table, const char* key) {
  table = lua_absindex(L, table);
  lua_pushstring(L, key);
  lua_rawget(L, table);
}

// What a guarded function returns to raise the value on top of the stack (e.g. a table
// carrying what an interrupted run measured) as its Lua error, once its C++ frames are gone.
constexpr int kRaiseTop = -1;

template <lua_CFunction F>
int guarded(lua_State* L) {
  {
    std::string message;
    try {
      const int results = F(L);
      if (results != kRaiseTop) return results;
    } catch (const std::exception& e) {
      message = e.what();
      push_error_message(L, message.c_str());
    } catch (...) {
      push_error_message(L, "unknown C++ exception");
    }
  }
  return lua_error(L);
}

}  // namespace sotvsa::lua
