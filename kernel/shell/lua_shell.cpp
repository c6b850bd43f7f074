#include "lua_shell.hpp"

#include "lua_api.hpp"

#include "sotvsa/kernel/factory.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <lua.hpp>
#include <readline/history.h>
#include <readline/readline.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <set>

namespace sotvsa {

namespace {

int traceback(lua_State* L) {
  const char* msg = lua_tostring(L, 1);
  if (!msg) msg = luaL_tolstring(L, 1, nullptr);
  luaL_traceback(L, L, msg, 1);
  return 1;
}

bool quit_requested(lua_State* L) {
  lua_getfield(L, LUA_REGISTRYINDEX, "sotvsa.quit");
  const bool q = lua_toboolean(L, -1);
  lua_pop(L, 1);
  return q;
}

// Incomplete chunk: the parser stopped at the end of the input.
bool incomplete(lua_State* L, int status) {
  if (status != LUA_ERRSYNTAX) return false;
  const char* msg = lua_tostring(L, -1);
  const std::string m = msg ? msg : "";
  return m.size() >= 5 && m.compare(m.size() - 5, 5, "<eof>") == 0;
}

// Calls the function at index 1 and prints what it returns, tab-separated.
int run_and_print(lua_State* L) {
  lua_call(L, 0, LUA_MULTRET);
  const int n = lua_gettop(L);
  for (int i = 1; i <= n; ++i) {
    std::fputs(luaL_tolstring(L, i, nullptr), stdout);
    lua_pop(L, 1);
    std::fputs(i < n ? "\t" : "\n", stdout);
  }
  std::fflush(stdout);
  return 0;
}

LuaShell* completion_shell = nullptr;

// Ctrl-C: stop the run in progress (foreground or background) after its current tick,
// and interrupt the Lua code being run (as the standalone lua does, through a hook).
// A second Ctrl-C before the shell is back at its prompt kills the process.
Graph* interrupt_graph = nullptr;
lua_State* interrupt_lua = nullptr;
volatile std::sig_atomic_t interrupts = 0;

void interrupt_hook(lua_State* L, lua_Debug*) {
  lua_sethook(L, nullptr, 0, 0);
  luaL_error(L, "interrupted");
}

void on_interrupt(int sig) {
  interrupts = interrupts + 1;
  if (interrupts >= 2) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  // write() is async-signal-safe; the run stops and the tracers flush their files.
  static const char note[] = "\n(stopping after this tick; interrupt again to kill at once, cutting trace files short)\n";
  [[maybe_unused]] const ssize_t w = ::write(STDERR_FILENO, note, sizeof note - 1);
  if (interrupt_graph) interrupt_graph->request_stop();
  if (interrupt_lua) lua_sethook(interrupt_lua, interrupt_hook, LUA_MASKCALL | LUA_MASKRET | LUA_MASKCOUNT, 1);
}

char* completion_generator(const char* text, int state) {
  static std::vector<std::string> matches;
  static std::size_t next = 0;
  if (state == 0) {
    matches = completion_shell ? completion_shell->completions(text) : std::vector<std::string>{};
    next = 0;
  }
  if (next >= matches.size()) return nullptr;
  return strdup(matches[next++].c_str());
}

char** attempted_completion(const char* text, int, int) {
  rl_attempted_completion_over = 1;  // no file-name fallback
  return rl_completion_matches(text, completion_generator);
}

std::string history_file() {
  const char* home = std::getenv("HOME");
  return home ? std::string(home) + "/.sotvsa_history" : "";
}

}  // namespace

LuaShell::LuaShell(Graph& graph) : graph_(graph), L_(luaL_newstate()) {
  luaL_openlibs(L_);
  lua::open_api(L_, graph_);
}

LuaShell::~LuaShell() {
  graph_.stop();
  lua_close(L_);
}

bool LuaShell::call_protected(int nargs, int nresults) {
  interrupts = 0;
  interrupt_graph = &graph_;
  interrupt_lua = L_;
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);  // `kill` stops the run cleanly too: recorded rows are kept
  struct Disarm {
    lua_State* L;
    ~Disarm() {
      interrupt_lua = nullptr;  // a Ctrl-C at the prompt only stops a background run
      lua_sethook(L, nullptr, 0, 0);
    }
  } disarm{L_};
  const int base = lua_gettop(L_) - nargs;
  lua_pushcfunction(L_, traceback);
  lua_insert(L_, base);
  const int status = lua_pcall(L_, nargs, nresults, base);
  lua_remove(L_, base);
  if (status != LUA_OK) {
    std::fprintf(stderr, "error: %s\n", lua_tostring(L_, -1));
    std::fflush(stderr);
    lua_pop(L_, 1);
    return false;
  }
  return true;
}

void LuaShell::report_background_failure() {
  if (graph_.running()) return;
  const std::string error = graph_.last_run_error();
  if (error.empty() || error == reported_error_) return;
  reported_error_ = error;
  std::fprintf(stderr, "the background run stopped on an error at tick %lld: %s\n",
               static_cast<long long>(graph_.now()), error.c_str());
  std::fflush(stderr);
}

bool LuaShell::run_file(const std::string& path, const std::vector<std::string>& args) {
  // arg table as the standalone lua does: arg[0] = script, arg[1..] = arguments
  lua_createtable(L_, static_cast<int>(args.size()), 2);
  lua_pushstring(L_, path.c_str());
  lua_seti(L_, -2, 0);
  // arg[-1]: this program, so a script can run others in fresh processes
  char exe[4096];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  lua_pushstring(L_, n > 0 ? std::string(exe, static_cast<std::size_t>(n)).c_str() : "sotvsa");
  lua_seti(L_, -2, -1);
  for (std::size_t i = 0; i < args.size(); ++i) {
    lua_pushstring(L_, args[i].c_str());
    lua_seti(L_, -2, static_cast<lua_Integer>(i + 1));
  }
  lua_setglobal(L_, "arg");
  if (luaL_loadfile(L_, path.c_str()) != LUA_OK) {
    std::fprintf(stderr, "error: %s\n", lua_tostring(L_, -1));
    lua_pop(L_, 1);
    return false;
  }
  for (const auto& a : args) lua_pushstring(L_, a.c_str());
  return call_protected(static_cast<int>(args.size()), 0);
}

bool LuaShell::run_chunk(const std::string& code, const std::string& chunk_name) {
  if (luaL_loadbuffer(L_, code.data(), code.size(), chunk_name.c_str()) != LUA_OK) {
    std::fprintf(stderr, "error: %s\n", lua_tostring(L_, -1));
    lua_pop(L_, 1);
    return false;
  }
  return call_protected(0, 0);
}

std::vector<std::string> LuaShell::completions(const std::string& word) const {
  std::set<std::string> out;
  auto offer = [&](const std::string& candidate) {
    if (candidate.compare(0, word.size(), word) == 0) out.insert(candidate);
  };
  const auto sep = word.find_last_of(".:");
  std::vector<Entity*> entities;
  graph_.between_ticks([&] { entities = graph_.entities(); });
  if (sep != std::string::npos) {
    // "knee." or "knee:" (or E.knee.): members of that entity
    std::string head = word.substr(0, sep);
    if (head.rfind("E.", 0) == 0) head = head.substr(2);
    const char kind = word[sep];
    const std::string prefix = word.substr(0, sep + 1);
    std::string entity_name = head;
    // a Lua global holding an entity proxy: use its name
    // raw access: completion runs outside any protected call, so no metamethod may run
    lua_pushglobaltable(L_);
    lua_pushlstring(L_, head.data(), head.size());
    lua_rawget(L_, -2);
    if (lua_type(L_, -1) == LUA_TUSERDATA && luaL_testudata(L_, -1, "sotvsa.entity"))
      entity_name = static_cast<const char*>(lua_touserdata(L_, -1));
    lua_pop(L_, 2);
    if (head == "E") {
      for (Entity* e : entities) offer("E." + e->name());
      return {out.begin(), out.end()};
    }
    graph_.between_ticks([&] {
      Entity* e = graph_.find(entity_name);
      if (!e) return;
      if (kind == ':') {
        for (const auto& c : e->commands()) offer(prefix + c.name + "(");
      } else {
        for (const auto& s : e->signals()) offer(prefix + s->name());
        for (const auto& p : e->parameters()) offer(prefix + p.name);
      }
    });
    return {out.begin(), out.end()};
  }
  for (Entity* e : entities) offer(e->name());
  for (const char* const* n = lua::api_names(); *n; ++n) offer(*n);
  for (const EntityClass* c : EntityFactory::instance().classes()) offer(c->name);
  // Lua globals (print, math, user variables)
  lua_pushglobaltable(L_);
  lua_pushnil(L_);
  while (lua_next(L_, -2) != 0) {
    if (lua_type(L_, -2) == LUA_TSTRING) offer(lua_tostring(L_, -2));
    lua_pop(L_, 1);
  }
  lua_pop(L_, 1);
  return {out.begin(), out.end()};
}

void LuaShell::repl() {
  const bool tty = isatty(STDIN_FILENO);
  const std::string hist = history_file();
  if (tty) {
    completion_shell = this;
    rl_attempted_completion_function = attempted_completion;
    rl_completer_word_break_characters = const_cast<char*>(" \t\n\"'`@$><=;|&{(,+-*/%^#~[]");
    if (!hist.empty()) read_history(hist.c_str());
    std::printf("sotvsa shell (Lua 5.4). help() for the API, Tab to complete, Ctrl-D to leave.\n");
  }
  auto read_line = [&](const char* prompt, std::string& line) -> bool {
    if (tty) {
      char* raw = readline(prompt);
      if (!raw) return false;
      line = raw;
      std::free(raw);
      return true;
    }
    return static_cast<bool>(std::getline(std::cin, line));
  };
  std::string line;
  while (!quit_requested(L_) && read_line("> ", line)) {
    if (line.empty()) continue;
    std::string chunk = line;
    // An expression prints its value ("knee.tau(10)"); otherwise a statement, perhaps on
    // several lines.
    std::string as_expr = "return " + chunk;
    int status = luaL_loadbuffer(L_, as_expr.data(), as_expr.size(), "=stdin");
    if (status != LUA_OK) {
      lua_pop(L_, 1);
      status = luaL_loadbuffer(L_, chunk.data(), chunk.size(), "=stdin");
      bool abandoned = false;
      while (incomplete(L_, status)) {
        std::string more;
        if (!read_line(">> ", more)) {  // EOF inside a statement: drop it
          lua_pop(L_, 1);
          abandoned = true;
          break;
        }
        lua_pop(L_, 1);
        chunk += "\n" + more;
        status = luaL_loadbuffer(L_, chunk.data(), chunk.size(), "=stdin");
      }
      if (abandoned) break;
    }
    if (tty) {
      add_history(chunk.c_str());
      if (!hist.empty()) append_history(1, hist.c_str());
    }
    if (status != LUA_OK) {
      std::fprintf(stderr, "error: %s\n", lua_tostring(L_, -1));
      std::fflush(stderr);
      lua_pop(L_, 1);
      continue;
    }
    // Run the chunk and print its results inside one protected call: a __tostring that
    // raises (e.g. a proxy of a deleted entity) is then an ordinary error.
    lua_pushcfunction(L_, run_and_print);
    lua_insert(L_, -2);
    call_protected(1, 0);
    report_background_failure();
  }
  if (tty) std::printf("\n");
}

}  // namespace sotvsa
