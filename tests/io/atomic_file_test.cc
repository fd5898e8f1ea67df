#include "skelpipe/io/atomic_file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <stdlib.h>

#include "support/file_bytes.h"
#include "support/temp_dir.h"

namespace skelpipe::io {
namespace {

using skelpipe::testing::TempDir;
using skelpipe::testing::file_bytes;

std::span<const char> span_of(const std::string& s) { return {s.data(), s.size()}; }

TEST(TemporaryPathFor, IsAHiddenFileInTheSameFolder) {
  const std::filesystem::path dest = "/some/folder/out.glb";
  const std::filesystem::path a = temporary_path_for(dest);
  const std::filesystem::path b = temporary_path_for(dest);
  EXPECT_EQ(a.parent_path(), dest.parent_path());  // same file system: rename is atomic
  EXPECT_TRUE(a.filename().string().starts_with(".out.glb.skelpipe-tmp-")) << a;
  EXPECT_NE(a, b) << "two writes in one process must not share a temporary";
}

TEST(WriteFileAtomic, WritesTheBytesAndNothingElse) {
  TempDir dir;
  const std::string bytes("binary\0data\n", 12);
  ASSERT_TRUE(write_file_atomic(dir / "a.bin", span_of(bytes)));
  EXPECT_EQ(file_bytes(dir / "a.bin"), bytes);
  EXPECT_EQ(dir.names(), (std::vector<std::string>{"a.bin"}));
}

TEST(WriteFileAtomic, ReplacesAnExistingFile) {
  TempDir dir;
  ASSERT_TRUE(write_file_atomic(dir / "a.txt", span_of(std::string(1000, 'x'))));
  ASSERT_TRUE(write_file_atomic(dir / "a.txt", span_of("short")));
  EXPECT_EQ(file_bytes(dir / "a.txt"), "short");
  EXPECT_EQ(dir.names(), (std::vector<std::string>{"a.txt"}));
}

TEST(WriteFileAtomic, FailsInAMissingFolderAndLeavesNothing) {
  TempDir dir;
  Status s = write_file_atomic(dir / "missing" / "a.txt", span_of("x"));
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message().find("a.txt"), std::string::npos) << s.error().message();
  EXPECT_TRUE(dir.names().empty());
}

TEST(WriteFileAtomic, KeepsTheOldFileWhenTheNewOneCannotBeWritten) {
  TempDir dir;
  ASSERT_TRUE(write_file_atomic(dir / "a.txt", span_of("old")));
  // A folder in the way of the rename: the old content must stay and no temporary remain.
  std::filesystem::create_directories(dir / "b.txt" / "occupied");
  Status s = write_file_atomic(dir / "b.txt", span_of("new"));
  EXPECT_FALSE(s);
  EXPECT_EQ(file_bytes(dir / "a.txt"), "old");
  EXPECT_EQ(dir.names(), (std::vector<std::string>{"a.txt", "b.txt"}));
}

TEST(WriteFilesAtomic, WritesEveryFile) {
  TempDir dir;
  const std::string bin = "BIN", gltf = "{}";
  const std::vector<PendingFile> files = {{dir / "x.bin", span_of(bin)},
                                          {dir / "x.gltf", span_of(gltf)}};
  ASSERT_TRUE(write_files_atomic(files));
  EXPECT_EQ(file_bytes(dir / "x.bin"), "BIN");
  EXPECT_EQ(file_bytes(dir / "x.gltf"), "{}");
  EXPECT_EQ(dir.names(), (std::vector<std::string>{"x.bin", "x.gltf"}));
}

TEST(WriteFilesAtomic, LeavesNoFileWhenALaterOneFails) {
  TempDir dir;
  const std::string bin = "BIN", gltf = "{}";
  // The second file's folder is missing: creating its temporary fails.
  const std::vector<PendingFile> files = {{dir / "x.bin", span_of(bin)},
                                          {dir / "missing" / "x.gltf", span_of(gltf)}};
  EXPECT_FALSE(write_files_atomic(files));
  EXPECT_TRUE(dir.names().empty());
}

TEST(WriteFilesAtomic, LeavesNoFileWhenTheLastRenameFails) {
  TempDir dir;
  const std::string bin = "BIN", gltf = "{}";
  std::filesystem::create_directories(dir / "x.gltf" / "occupied");
  const std::vector<PendingFile> files = {{dir / "x.bin", span_of(bin)},
                                          {dir / "x.gltf", span_of(gltf)}};
  EXPECT_FALSE(write_files_atomic(files));
  // "On error the temporaries are removed": and the .bin renamed before the failure must not
  // stay behind as a file without its .gltf.
  EXPECT_EQ(dir.names(), (std::vector<std::string>{"x.gltf"}));
}

TEST(WriteFilesAtomic, RestoresThePreviousOutputWhenTheLastRenameFails) {
  TempDir dir;
  const std::string old_bin = "OLD", bin = "NEW", gltf = "{}";
  ASSERT_TRUE(write_file_atomic(dir / "x.bin", span_of(old_bin)));
  std::filesystem::create_directories(dir / "x.gltf" / "occupied");
  const std::vector<PendingFile> files = {{dir / "x.bin", span_of(bin)},
                                          {dir / "x.gltf", span_of(gltf)}};
  EXPECT_FALSE(write_files_atomic(files));
  // One unit: the new .bin must not replace the old one when its .gltf cannot follow.
  EXPECT_EQ(file_bytes(dir / "x.bin"), "OLD");
  EXPECT_EQ(dir.names(), (std::vector<std::string>{"x.bin", "x.gltf"}));
}

TEST(WriteFilesAtomic, LeavesNoSecondNameAfterReplacingAPreviousOutput) {
  TempDir dir;
  const std::string old_bin = "OLD", bin = "NEW", gltf = "{}";
  ASSERT_TRUE(write_file_atomic(dir / "x.bin", span_of(old_bin)));
  const std::vector<PendingFile> files = {{dir / "x.bin", span_of(bin)},
                                          {dir / "x.gltf", span_of(gltf)}};
  ASSERT_TRUE(write_files_atomic(files));
  EXPECT_EQ(file_bytes(dir / "x.bin"), "NEW");
  EXPECT_EQ(dir.names(), (std::vector<std::string>{"x.bin", "x.gltf"}));
}

}  // namespace
}  // namespace skelpipe::io
