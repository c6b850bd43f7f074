#include "lua_shell.hpp"

#include "line_reader.hpp"
#include "lua_api.hpp"

#include "sotvsa/kernel/factory.hpp"
#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include <lua.hpp>
#include <dirent.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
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

namespace {
// The function whose string argument is being typed: "load_plugin(\"st" -> load_plugin.
std::string string_argument_of(const std::string& line_so_far, const std::string& word) {
  const std::string before = line_so_far.substr(0, line_so_far.size() - std::min(word.size(), line_so_far.size()));
  if (before.empty() || (before.back() != '"' && before.back() != '\'')) return "";
  std::size_t end = before.size() - 1;
  while (end > 0 && before[end - 1] == ' ') --end;
  if (end == 0 || before[end - 1] != '(') return "";
  std::size_t begin = end - 1;
  while (begin > 0 && (std::isalnum(static_cast<unsigned char>(before[begin - 1])) || before[begin - 1] == '_')) --begin;
  return before.substr(begin, end - 1 - begin);
}

// Plugin names load_plugin() finds: the *.so files of its search path that locate()
// (the loader's own naming rule) resolves by name.
std::vector<std::string> loadable_plugins() {
  const PluginLoader& loader = PluginLoader::instance();
  std::set<std::string> names;
  for (const std::string& dir : loader.search_path()) {
    DIR* d = ::opendir(dir.c_str());
    if (!d) continue;
    while (const dirent* entry = ::readdir(d)) {
      const std::string file = entry->d_name;
      if (file.size() > 3 && file.ends_with(".so") && !loader.locate(file.substr(0, file.size() - 3)).empty())
        names.insert(file.substr(0, file.size() - 3));
    }
    ::closedir(d);
  }
  return {names.begin(), names.end()};
}
}  // namespace

std::vector<std::string> LuaShell::completions(const std::string& word, const std::string& line_so_far) const {
  std::set<std::string> out;
  auto offer = [&](const std::string& candidate) {
    if (candidate.compare(0, word.size(), word) == 0) out.insert(candidate);
  };
  if (const std::string fn = string_argument_of(line_so_far, word); !fn.empty()) {
    if (fn == "load_plugin")
      for (const std::string& p : loadable_plugins()) offer(p);
    if (fn == "new")
      for (const EntityClass* c : EntityFactory::instance().classes()) offer(c->name);
    return {out.begin(), out.end()};
  }
  const auto sep = word.find_last_of(".:");
  if (sep != std::string::npos) {
    // "knee." or "knee:" (knee a variable holding an entity), or "E.knee.": its members
    const std::string head = word.substr(0, sep);
    const char kind = word[sep];
    const std::string prefix = word.substr(0, sep + 1);
    if (head == "E") {
      if (kind == '.')
        graph_.between_ticks([&] {
          for (Entity* e : graph_.entities()) offer("E." + e->name());
        });
      return {out.begin(), out.end()};
    }
    std::string entity_name;
    if (head.rfind("E.", 0) == 0 && head.find('.', 2) == std::string::npos) {
      entity_name = head.substr(2);
    } else if (head.find_first_of(".:") == std::string::npos) {
      // raw access: completion runs outside any protected call, so no metamethod may run
      lua_pushglobaltable(L_);
      lua_pushlstring(L_, head.data(), head.size());
      lua_rawget(L_, -2);
      if (lua_type(L_, -1) == LUA_TUSERDATA && luaL_testudata(L_, -1, "sotvsa.entity"))
        entity_name = static_cast<const char*>(lua_touserdata(L_, -1));
      lua_pop(L_, 2);
    }
    if (entity_name.empty()) return {};  // not an entity: nothing there would work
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
  // Lua globals: the API, print, math, the user's variables (an entity's name alone is
  // not a variable: E.name reaches it)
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
  LineReader reader([this](const std::string& line_so_far, const std::string& word) {
    return completions(word, line_so_far);
  });
  if (reader.terminal())
    std::printf("sotvsa shell (Lua 5.4). help() for the API, Tab to complete, Ctrl-C clears the line, "
                "Ctrl-D leaves.\n");
  // Ctrl-C at a prompt also stops a background run (after its tick), as during a command.
  auto interrupted = [this] {
    if (!graph_.running()) return;
    graph_.request_stop();
    std::fprintf(stderr, "(stopping the background run after this tick)\n");
  };
  std::string line;
  while (!quit_requested(L_)) {
    const LineReader::Status read = reader.read("> ", line);
    if (read == LineReader::Status::End) break;
    if (read == LineReader::Status::Interrupted) {
      interrupted();
      continue;
    }
    if (line.empty()) continue;
    std::string chunk = line;
    // An expression prints its value ("knee.tau(10)"); otherwise a statement, perhaps on
    // several lines.
    std::string as_expr = "return " + chunk;
    int status = luaL_loadbuffer(L_, as_expr.data(), as_expr.size(), "=stdin");
    LineReader::Status more_status = LineReader::Status::Line;
    if (status != LUA_OK) {
      lua_pop(L_, 1);
      status = luaL_loadbuffer(L_, chunk.data(), chunk.size(), "=stdin");
      while (incomplete(L_, status)) {
        lua_pop(L_, 1);
        std::string more;
        more_status = reader.read(">> ", more);
        if (more_status != LineReader::Status::Line) break;  // Ctrl-C or EOF: the statement is dropped
        chunk += "\n" + more;
        status = luaL_loadbuffer(L_, chunk.data(), chunk.size(), "=stdin");
      }
    }
    if (more_status == LineReader::Status::End) break;
    if (more_status == LineReader::Status::Interrupted) {
      interrupted();
      continue;
    }
    reader.remember(chunk);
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
  if (reader.terminal()) std::printf("\n");
}

}  // namespace sotvsa
