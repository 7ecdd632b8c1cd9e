// Replays every input under tests/fuzz/corpus/<target>/ (seeds and what the fuzzers found)
// through the same entry points as the libFuzzer targets: each must end normally.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "fuzz/fuzz_targets.hpp"

namespace fs = std::filesystem;

TEST(FuzzRegressions, EveryCorpusInputEndsCleanly) {
  const fs::path corpus = fs::path(DEPTHNAV_SOURCE_DIR) / "tests" / "fuzz" / "corpus";
  size_t inputs = 0;
  for (const auto& t : depthnav::fuzz::targets()) {
    const fs::path dir = corpus / t.name;
    EXPECT_TRUE(fs::is_directory(dir)) << "no seed corpus for fuzz target " << t.name;
    if (!fs::is_directory(dir)) continue;
    size_t seeds = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
      ++seeds;
      std::ifstream in(e.path(), std::ios::binary);
      std::stringstream s;
      s << in.rdbuf();
      const std::string bytes = s.str();
      SCOPED_TRACE(e.path().string());
      EXPECT_NO_THROW(t.run(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
      ++inputs;
    }
    EXPECT_GT(seeds, 0u) << "empty seed corpus for fuzz target " << t.name;
  }
  EXPECT_GT(inputs, 6u);  // at least a seed per target
}
