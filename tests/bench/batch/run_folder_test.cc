#include "bench/batch/run_folder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("usvs_run_folder_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(RunFolder, OneLockAtATime) {
  const fs::path dir = scratch("lock");
  {
    const DirectoryLock first(dir);
    EXPECT_THROW(DirectoryLock second(dir), InputError);  // another run (another open file) is refused
  }
  EXPECT_NO_THROW(DirectoryLock again(dir));  // released with the first
  EXPECT_THROW(DirectoryLock(dir / "no" / "such"), InputError);
}

TEST(RunFolder, AtomicWriteReplacesTheFileWhole) {
  const fs::path dir = scratch("write");
  const std::string path = (dir / "summary.json").string();
  write_text_atomically(path, "old");
  write_text_atomically(path, "{\"new\": true}\n");
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), "{\"new\": true}\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_THROW(write_text_atomically((dir / "no" / "such.json").string(), "x"), InputError);
}

}  // namespace
}  // namespace usvs::bench
