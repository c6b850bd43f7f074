// The Lua shell: Lua 5.4 bound to one Graph.
//
// The binding is the only place where Lua meets the kernel. Every API call is run
// through Graph::between_ticks, so while the graph runs in the background (real time)
// a change made from the shell is applied between two ticks; no Lua ever runs inside
// a tick. C++ errors become Lua errors carrying the Lua file and line; the graph keeps
// its state, and the REPL keeps going.
#pragma once

#include <string>
#include <vector>

struct lua_State;

namespace sotvsa {

class Graph;

class LuaShell {
public:
  explicit LuaShell(Graph& graph);
  ~LuaShell();
  LuaShell(const LuaShell&) = delete;
  LuaShell& operator=(const LuaShell&) = delete;

  // Each returns true on success; on error prints the message to stderr.
  bool run_file(const std::string& path, const std::vector<std::string>& args);
  bool run_chunk(const std::string& code, const std::string& chunk_name = "=(command line)");
  // Interactive loop (readline on a terminal, plain lines otherwise). Returns at EOF or quit().
  void repl();

  // Completion candidates for a word being typed, only names that work where they are
  // typed: Lua globals (the API, variables); after "e." or "e:" (e a variable holding an
  // entity, or E.name) the signals, parameters and commands of e; after E. the entity
  // names; inside load_plugin(" the plugins found, inside new(" the classes.
  // `line_so_far` is the line up to the word.
  std::vector<std::string> completions(const std::string& word, const std::string& line_so_far = {}) const;

  lua_State* state() const { return L_; }
  Graph& graph() const { return graph_; }

private:
  // Runs the function on top of the stack with a traceback handler; prints errors.
  bool call_protected(int nargs, int nresults);
  // Between two commands: say once that a background run ended on an error.
  void report_background_failure();
  Graph& graph_;
  std::string reported_error_;
  lua_State* L_;
};

}  // namespace sotvsa
