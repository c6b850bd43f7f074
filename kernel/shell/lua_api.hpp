// The Lua API of the shell: global functions (new, plug, run, help, ...) and the entity
// and signal proxies. See README "A tour of the shell" for what a user types.
#pragma once

struct lua_State;

namespace sotvsa {
class Graph;
class LuaShell;
namespace lua {
void open_api(lua_State* L, Graph& graph);
}  // namespace lua
}  // namespace sotvsa
