// The normal suite's side of a fuzz target: every committed input of the target (its seed
// corpus and the input of each crash it found, corpus/<target>/) replayed through the
// target's own checks, in a plain build, so that a crash fixed once stays fixed.
// FUZZ_CORPUS_DIR names the folder, FUZZ_REPLAY_SUITE the test suite (LcmMessages, ...);
// a failing check aborts, after the file's name.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

TEST(FUZZ_REPLAY_SUITE, EveryCommittedInputPassesTheTargetsChecks) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(FUZZ_CORPUS_DIR))
    if (entry.is_regular_file()) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty()) << "no inputs in " << FUZZ_CORPUS_DIR;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    std::fprintf(stderr, "replaying %s (%zu bytes)\n", f.c_str(), bytes.size());
    EXPECT_EQ(LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), 0) << f;
  }
}
