// Runtime plugins: shared libraries that register entity classes when loaded.
//
// A plugin is one .so that defines, with SOTVSA_PLUGIN, the C symbol
// `sotvsa_plugin_info`. The loader finds `<name>.so` on the search path
// (SOTVSA_PLUGIN_PATH, then <libdir>/sotvsa/plugins next to the installed kernel library,
// then the build tree's plugins/ folder), checks that the
// plugin was built against this kernel's ABI and with the same Eigen configuration
// (build_config.hpp: Eigen values cross the boundary) and registers its classes. Plugins are
// never unloaded: entity code must outlive every entity.
//
//   SOTVSA_PLUGIN("myplugin", "what it provides") {
//     factory.add<MyEntity>("MyEntity", "what it does");
//   }
#pragma once

#include "sotvsa/kernel/build_config.hpp"
#include "sotvsa/kernel/factory.hpp"
#include "sotvsa/kernel/version.hpp"

#include <deque>
#include <string>
#include <vector>

namespace sotvsa {

// `abi` first, in every ABI: the loader reads it before anything else of the layout.
struct PluginInfo {
  int abi;                     // SOTVSA_KERNEL_ABI the plugin was built against
  const char* kernel_version;  // SOTVSA_VERSION_STRING the plugin was built against
  const char* name;
  const char* description;
  void (*register_classes)(EntityFactory& factory);
  BuildConfig build;           // the plugin's Eigen configuration, seen by its compiler
};

struct LoadedPlugin {
  std::string name, path, description;
};

class PluginLoader {
public:
  static PluginLoader& instance();

  // SOTVSA_PLUGIN_PATH entries, then the plugin folders found next to libsotvsa_kernel.so.
  std::vector<std::string> search_path() const;
  // Load by name ("vsa") or by path ("./my.so"). Loading twice is a no-op.
  const LoadedPlugin& load(const std::string& name_or_path);
  const std::deque<LoadedPlugin>& loaded() const { return loaded_; }
  // Where `name` would be loaded from, or "" if nowhere.
  std::string locate(const std::string& name) const;

private:
  PluginLoader() = default;
  std::deque<LoadedPlugin> loaded_;  // a deque: references from load() stay valid
};

}  // namespace sotvsa

#define SOTVSA_PLUGIN(NAME, DESCRIPTION)                                                        \
  static void sotvsa_plugin_register_(::sotvsa::EntityFactory& factory);                       \
  extern "C" __attribute__((visibility("default"))) const ::sotvsa::PluginInfo*                \
  sotvsa_plugin_info() {                                                                        \
    static const ::sotvsa::PluginInfo info{SOTVSA_KERNEL_ABI, SOTVSA_VERSION_STRING, NAME, DESCRIPTION, \
                                           &sotvsa_plugin_register_, ::sotvsa::this_build_config}; \
    return &info;                                                                               \
  }                                                                                             \
  static void sotvsa_plugin_register_([[maybe_unused]] ::sotvsa::EntityFactory& factory)
