// Runtime plugins: found by name on the search path, checked, registered once; and
// errors that say which problem it was and where the loader looked.
//
// The loader and the factory are process-wide, so each test holds whatever order the
// tests run in (ctest runs them one process each; the binary alone runs them all).
#include "test_entities.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

using namespace sotvsa;
using namespace sotvsa::test;
using testing::HasSubstr;

namespace {
const std::string kTestDir = KT_PLUGIN_DIR;
const std::string kStdDir = SOTVSA_PLUGIN_BUILD_DIR;

// The same folder or file, however it is spelled ("lib/../plugins" vs "plugins").
std::string canonical(const std::string& path) { return std::filesystem::weakly_canonical(path).string(); }

// Sets SOTVSA_PLUGIN_PATH for the duration of a test.
struct PluginPath {
  explicit PluginPath(const std::string& value) { ::setenv("SOTVSA_PLUGIN_PATH", value.c_str(), 1); }
  ~PluginPath() { ::unsetenv("SOTVSA_PLUGIN_PATH"); }
};
}  // namespace

TEST(Plugins, StdLoadsByNameFromTheBuildFolder) {
  const LoadedPlugin& p = PluginLoader::instance().load("std");
  EXPECT_EQ(p.name, "std");
  EXPECT_EQ(canonical(p.path), canonical(kStdDir + "/std.so"));
  const EntityClass* sum = EntityFactory::instance().find("Sum");
  ASSERT_NE(sum, nullptr);
  EXPECT_EQ(sum->plugin, "std");
  Graph g;
  EXPECT_EQ(g.create("Sum", "s").class_name(), "Sum");
}

TEST(Plugins, LoadingTwiceIsANoOp) {
  auto& loader = PluginLoader::instance();
  loader.load("std");
  const auto n_loaded = loader.loaded().size();
  const auto n_classes = EntityFactory::instance().classes().size();
  EXPECT_NO_THROW(loader.load("std"));
  EXPECT_NO_THROW(loader.load(kStdDir + "/std.so"));  // the same plugin by its path
  EXPECT_EQ(loader.loaded().size(), n_loaded);
  EXPECT_EQ(EntityFactory::instance().classes().size(), n_classes);
}

TEST(Plugins, UnknownNameSaysItWasNotFoundAndListsWhereItLooked) {
  PluginPath env(kTestDir + ":/nonexistent/folder");
  const std::string msg = error_of([] { PluginLoader::instance().load("no_such_plugin"); });
  EXPECT_THAT(msg, HasSubstr("plugin 'no_such_plugin' not found"));
  EXPECT_THAT(msg, HasSubstr("no_such_plugin.so"));
  EXPECT_THAT(msg, HasSubstr(kTestDir));
  EXPECT_THAT(msg, HasSubstr("/nonexistent/folder"));
  for (const auto& dir : PluginLoader::instance().search_path()) EXPECT_THAT(msg, HasSubstr(dir));
  EXPECT_THAT(msg, HasSubstr("SOTVSA_PLUGIN_PATH"));
}

TEST(Plugins, SharedLibraryWithoutTheSymbolIsNotAPlugin) {
  const std::string path = kTestDir + "/kt_notplugin.so";
  const std::string msg = error_of([&] { PluginLoader::instance().load(path); });
  EXPECT_THAT(msg, HasSubstr("'" + path + "' is not a sotvsa plugin"));
  EXPECT_THAT(msg, HasSubstr("sotvsa_plugin_info"));
}

TEST(Plugins, FileThatIsNotASharedLibrarySaysItCannotBeLoaded) {
  const std::string path = testing::TempDir() + "/kt_text.so";
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("not an ELF file\n", f);
  std::fclose(f);
  const std::string msg = error_of([&] { PluginLoader::instance().load(path); });
  EXPECT_THAT(msg, HasSubstr("cannot load '" + path + "'"));
  std::remove(path.c_str());
}

TEST(Plugins, PluginBuiltAgainstAnotherKernelAbiIsRefusedNamingBoth) {
  PluginPath env(kTestDir);
  const std::string msg = error_of([] { PluginLoader::instance().load("kt_badabi"); });
  EXPECT_THAT(msg, HasSubstr("was built against kernel ABI 999"));
  EXPECT_THAT(msg, HasSubstr("this kernel has ABI " + std::to_string(SOTVSA_KERNEL_ABI)));
  EXPECT_THAT(msg, HasSubstr("rebuild the plugin"));
  for (const auto& p : PluginLoader::instance().loaded()) EXPECT_NE(p.name, "kt_badabi");
}

TEST(Plugins, PluginBuiltWithAnotherEigenConfigurationIsRefusedNamingBoth) {
  PluginPath env(kTestDir);
  const std::string msg = error_of([] { PluginLoader::instance().load("kt_eigen_align"); });
  EXPECT_THAT(msg, HasSubstr("kt_eigen_align.so' was built with another Eigen configuration than this kernel"));
  EXPECT_THAT(msg, HasSubstr("plugin: Eigen 3."));
  EXPECT_THAT(msg, HasSubstr("heap alignment 128 B"));
  EXPECT_THAT(msg, HasSubstr("kernel: " + describe(this_build_config)));
  EXPECT_THAT(msg, HasSubstr("rebuild the plugin with the kernel's compiler flags"));
  for (const auto& p : PluginLoader::instance().loaded()) EXPECT_NE(p.name, "kt_eigen_align");
}

TEST(BuildConfig, EveryLayoutSettingDecidesCompatibilityAndTheRestOnlyExplains) {
  const BuildConfig here = this_build_config;
  EXPECT_TRUE(eigen_compatible(here, here));
  const auto differs = [&](auto change) {
    BuildConfig other = here;
    change(other);
    return !eigen_compatible(here, other);
  };
  EXPECT_TRUE(differs([](BuildConfig& c) { c.eigen_version += 1; }));
  EXPECT_TRUE(differs([](BuildConfig& c) { c.max_align_bytes *= 2; }));
  EXPECT_TRUE(differs([](BuildConfig& c) { c.max_static_align_bytes *= 2; }));
  EXPECT_TRUE(differs([](BuildConfig& c) { c.malloc_already_aligned = !c.malloc_already_aligned; }));
  EXPECT_TRUE(differs([](BuildConfig& c) { c.index_bytes = 4; }));
  // -msse4.2 against SSE2, or an uninstrumented plugin in a TSan process, allocate alike.
  EXPECT_FALSE(differs([](BuildConfig& c) { c.vectorization = "SSE4.2"; }));
  EXPECT_FALSE(differs([](BuildConfig& c) { c.sanitizer = "thread"; }));
}

TEST(BuildConfig, DescriptionNamesEverySetting) {
  const BuildConfig c{30400, 32, 16, 0, 8, "AVX", "address"};
  EXPECT_EQ(describe(c), "Eigen 3.4.0, heap alignment 32 B, fixed-size alignment 16 B, blocks by Eigen's own aligned "
                         "scheme, 8-byte indices, vectorization AVX, sanitizer address");
}

TEST(Plugins, SotvsaPluginPathIsHonoured) {
  {
    PluginPath env("/nonexistent:" + kTestDir);
    EXPECT_EQ(PluginLoader::instance().locate("kt_good"), kTestDir + "/kt_good.so");
    const LoadedPlugin& p = PluginLoader::instance().load("kt_good");
    EXPECT_EQ(p.path, kTestDir + "/kt_good.so");
    EXPECT_EQ(p.description, "test plugin: one class, KtAnswer");
  }
  EXPECT_EQ(PluginLoader::instance().locate("kt_good"), "");  // not on the default path
  Graph g;
  Entity& e = g.create("KtAnswer", "a");
  EXPECT_EQ(EntityFactory::instance().get("KtAnswer").plugin, "kt_good");
  EXPECT_EQ(output<double>(g, "a.out")(0), 42.0);
  (void)e;
}

TEST(Plugins, SearchPathPutsTheEnvironmentFirst) {
  PluginPath env("/a:/b");
  const auto dirs = PluginLoader::instance().search_path();
  ASSERT_GE(dirs.size(), 3u);
  EXPECT_EQ(dirs[0], "/a");
  EXPECT_EQ(dirs[1], "/b");
  EXPECT_EQ(canonical(dirs[2]), canonical(kStdDir));  // then the build tree's plugins
}

TEST(Plugins, UnknownClassSuggestsLoadingAPluginAndListsKnownClasses) {
  Graph g;
  const std::string msg = error_of([&] { g.create("NoSuchClass", "x"); });
  EXPECT_THAT(msg, HasSubstr("unknown entity class 'NoSuchClass'"));
  EXPECT_THAT(msg, HasSubstr("Tracer"));  // built in, always known
  EXPECT_THAT(msg, HasSubstr("load_plugin"));
  EXPECT_EQ(g.find("x"), nullptr);
}

TEST(Plugins, RegisteringAClassNameTwiceNamesBothPlugins) {
  PluginLoader::instance().load("std");
  const std::string msg = error_of([] {
    EntityFactory::instance().add(EntityClass{"Sum", "again", "other", nullptr});
  });
  EXPECT_THAT(msg, HasSubstr("entity class 'Sum' is registered twice"));
  EXPECT_THAT(msg, HasSubstr("plugin 'std'"));
}
