// What every test program relies on from the way CTest runs it.
#include <gtest/gtest.h>

#include <string>

// ::testing::TempDir() is this build's own directory (sotvsa_add_test sets TEST_TMPDIR to
// <build>/test-tmp), not the machine's /tmp: the tests write fixed names there
// (wholebody_allocation_jump/, joint_stage_alloc.csv), and two builds testing at once on
// one machine (two worktrees, a plain and a sanitizer build) overwrote each other's
// files; the jump's allocation test then read another run's trace and failed.
TEST(TestEnvironment, TempDirIsThisBuildsOwn) {
  const std::string dir = ::testing::TempDir();
  const std::string build = SOTVSA_BINARY_DIR "/";
  EXPECT_EQ(dir.rfind(build, 0), 0u) << "TempDir() is " << dir << ", not under " << build
                                      << " (run the test through ctest, which sets TEST_TMPDIR)";
}
