// The one atomic writer (engine/io/atomic_file.hpp): a file is the old one or the new one, never a
// mixture, whatever fails.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "engine/io/atomic_file.hpp"
#include "tests/test_support.hpp"

using namespace nw;
namespace fs = std::filesystem;
using engine::io::AtomicFile;
using engine::io::AtomicWriteError;
using engine::io::write_file_atomic;

namespace {
const fs::path kRoot = test::scratch_root("nw_atomic_");
[[maybe_unused]] ::testing::Environment* const kCleanup = test::remove_at_exit(kRoot);
}  // namespace

TEST(AtomicFile, ReplacesWholeAndKeepsThePreviousOnRequest) {
  const fs::path d = test::fresh_test_dir(kRoot);
  const std::string p = (d / "t.csv").string();
  write_file_atomic(p, "one\n");
  EXPECT_EQ(test::read_file(p), "one\n");
  write_file_atomic(p, "two\n", {.keep_prev = true, .durable = true});
  EXPECT_EQ(test::read_file(p), "two\n");
  EXPECT_EQ(test::read_file(p + ".prev"), "one\n");
  write_file_atomic(p, "three\n");
  EXPECT_EQ(test::read_file(p), "three\n");
  EXPECT_EQ(test::read_file(p + ".prev"), "one\n");  // untouched without keep_prev
  EXPECT_FALSE(fs::exists(p + ".tmp"));
}

TEST(AtomicFile, AnUncommittedStreamLeavesTheOldFileAndNoTemporary) {
  const fs::path d = test::fresh_test_dir(kRoot);
  const std::string p = (d / "traj.csv").string();
  write_file_atomic(p, "good\n");
  {
    AtomicFile f(p);
    std::fputs("half a traj", f.stream());
    EXPECT_TRUE(fs::exists(f.temporary_path()));
  }  // destroyed without commit (an exception, a fall of the caller)
  EXPECT_EQ(test::read_file(p), "good\n");
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  AtomicFile g(p);
  g.write("new\n");
  g.commit();
  EXPECT_EQ(test::read_file(p), "new\n");
  EXPECT_THROW(g.commit(), AtomicWriteError);
}

TEST(AtomicFile, AFailureNamesTheFileAndChangesNothing) {
  const fs::path d = test::fresh_test_dir(kRoot);
  const std::string missing = (d / "no_such_folder" / "x.csv").string();
  try {
    write_file_atomic(missing, "x");
    FAIL() << "no error";
  } catch (const AtomicWriteError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  // the target is a folder: the rename fails, the folder and its content stay
  const fs::path folder = d / "a_folder";
  fs::create_directories(folder / "inside");
  EXPECT_THROW(write_file_atomic(folder.string(), "x"), AtomicWriteError);
  EXPECT_TRUE(fs::is_directory(folder / "inside"));
  EXPECT_FALSE(fs::exists(folder.string() + ".tmp"));
}
