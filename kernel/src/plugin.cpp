// Finding, checking and loading plugins (dlopen). Plugins are never unloaded.
#include "sotvsa/kernel/plugin.hpp"

#include "sotvsa/kernel/error.hpp"

#include <dlfcn.h>
#include <sys/stat.h>

#include <cstdlib>


namespace sotvsa {

namespace {
bool is_file(const std::string& path) {
  struct stat st{};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}
// The folder of libsotvsa_kernel.so itself: plugins are found relative to it, so a
// build tree and any install prefix work without compiled-in paths.
std::string kernel_library_dir() {
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&kernel_library_dir), &info) == 0 || !info.dli_fname) return "";
  std::string path = info.dli_fname;
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}
std::string joined(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : ", ") + i;
  return s.empty() ? "(nowhere)" : s;
}
}  // namespace

PluginLoader& PluginLoader::instance() {
  static PluginLoader loader;
  return loader;
}

std::vector<std::string> PluginLoader::search_path() const {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("SOTVSA_PLUGIN_PATH")) {
    std::string all = env;
    std::size_t start = 0;
    while (start <= all.size()) {
      const auto colon = all.find(':', start);
      const std::string dir = all.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
      if (!dir.empty()) dirs.push_back(dir);
      if (colon == std::string::npos) break;
      start = colon + 1;
    }
  }
  const std::string lib = kernel_library_dir();
  if (!lib.empty()) {
    for (const std::string& dir : {lib + "/sotvsa/plugins", lib + "/../plugins"})  // install, build tree
      if (struct stat st{}; ::stat(dir.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) dirs.push_back(dir);
  }
  return dirs;
}

std::string PluginLoader::locate(const std::string& name) const {
  if (name.find('/') != std::string::npos) return is_file(name) ? name : "";
  for (const auto& dir : search_path()) {
    const std::string path = dir + "/" + name + ".so";
    if (is_file(path)) return path;
  }
  return "";
}

const LoadedPlugin& PluginLoader::load(const std::string& name_or_path) {
  for (const auto& p : loaded_)
    if (p.name == name_or_path || p.path == name_or_path) return p;
  const std::string path = locate(name_or_path);
  if (path.empty())
    throw Error("plugin '" + name_or_path + "' not found", "load_plugin",
                "looked for " + name_or_path + ".so in: " + joined(search_path()) +
                    "; add its folder to SOTVSA_PLUGIN_PATH (colon-separated) or give a path");
  void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = ::dlerror();
    throw Error("cannot load '" + path + "': " + (why ? why : "unknown dlopen error"), "load_plugin",
                "is it a shared library built for this machine, with its dependencies installed?");
  }
  using InfoFn = const PluginInfo* (*)();
  auto info_fn = reinterpret_cast<InfoFn>(::dlsym(handle, "sotvsa_plugin_info"));
  if (!info_fn)
    throw Error("'" + path + "' is not a sotvsa plugin: it has no sotvsa_plugin_info symbol", "load_plugin",
                "a plugin defines its classes inside SOTVSA_PLUGIN(name, description) { ... }");
  const PluginInfo* info = info_fn();
  if (!info || info->abi != SOTVSA_KERNEL_ABI)
    throw Error("plugin '" + path + "' was built against kernel ABI " + std::to_string(info ? info->abi : -1) +
                    " (sotvsa " + (info && info->kernel_version ? info->kernel_version : "?") +
                    "), this kernel has ABI " + std::to_string(SOTVSA_KERNEL_ABI) + " (sotvsa " +
                    SOTVSA_VERSION_STRING + ")",
                "load_plugin", "rebuild the plugin against this version of sotvsa");
  if (!eigen_compatible(info->build, this_build_config))
    throw Error("plugin '" + path + "' was built with another Eigen configuration than this kernel; plugin: " +
                    describe(info->build) + "; kernel: " + describe(this_build_config),
                "load_plugin",
                "Eigen values cross between them and each would free what the other allocated: rebuild the "
                "plugin with the kernel's compiler flags (the same -march, -fsanitize and EIGEN_* definitions)");
  for (const auto& p : loaded_)
    if (p.name == info->name) return p;  // same plugin through another path
  EntityFactory& factory = EntityFactory::instance();
  factory.set_current_plugin(info->name);
  try {
    info->register_classes(factory);
  } catch (...) {
    factory.set_current_plugin("kernel");
    throw;
  }
  factory.set_current_plugin("kernel");
  loaded_.push_back(LoadedPlugin{info->name, path, info->description ? info->description : ""});
  return loaded_.back();
}

}  // namespace sotvsa
