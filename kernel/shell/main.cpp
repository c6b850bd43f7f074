// sotvsa: the Lua shell of the signal graph.
//
//   sotvsa                 interactive shell
//   sotvsa file.lua [args] run a script (arg[1..] = args)
//   sotvsa -i file.lua     run it, then stay interactive
//   sotvsa -e 'chunk'      run a chunk (may be repeated, and combined with a script)
#include "lua_shell.hpp"

#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/version.hpp"

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {
void usage() {
  std::printf(
      "usage: sotvsa [-i] [-e chunk]... [script.lua [args...]]\n"
      "  (no argument)  interactive shell with history and Tab completion\n"
      "  -i             stay interactive after the script and chunks\n"
      "  -e chunk       run a Lua chunk\n"
      "  -v, --version  print the version\n"
      "Plugins are searched in SOTVSA_PLUGIN_PATH (colon-separated), then the build and install folders.\n");
}
}  // namespace

int main(int argc, char** argv) {
  bool interactive = false;
  std::vector<std::string> chunks;
  std::string script;
  std::vector<std::string> script_args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (!script.empty()) {
      script_args.push_back(a);
    } else if (a == "-i") {
      interactive = true;
    } else if (a == "-e") {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "sotvsa: -e needs a chunk of Lua\n");
        return 2;
      }
      chunks.push_back(argv[++i]);
    } else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else if (a == "-v" || a == "--version") {
      std::printf("sotvsa %s (kernel ABI %d)\n", SOTVSA_VERSION_STRING, SOTVSA_KERNEL_ABI);
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "sotvsa: unknown option '%s'\n", a.c_str());
      usage();
      return 2;
    } else {
      script = a;
    }
  }
  sotvsa::Graph graph;
  sotvsa::LuaShell shell(graph);
  bool ok = true;
  for (const auto& c : chunks) ok = shell.run_chunk(c) && ok;
  if (!script.empty()) ok = shell.run_file(script, script_args) && ok;
  if (interactive || (script.empty() && chunks.empty())) {
    shell.repl();
    return 0;
  }
  if (graph.running()) {  // a script that ended with start{}: let the run finish
    std::fprintf(stderr, "sotvsa: waiting for the background run to end (Ctrl-C stops it)\n");
    ok = shell.run_chunk("wait()", "=(end of script)") && ok;
  }
  return ok ? 0 : 1;
}
