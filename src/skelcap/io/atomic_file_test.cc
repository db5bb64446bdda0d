#include "skelcap/io/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "skelcap/core/error.h"
#include "skelcap/core/testing/tmp_dir.h"

namespace skelcap {
namespace {
namespace fs = std::filesystem;

fs::path TmpDir(const std::string& name) { return test_util::FreshTmpDir("io_atomic_file", name); }

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int CountEntries(const fs::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFile, WritesContentsAndLeavesNoTemporary) {
  const fs::path dir = TmpDir("write");
  const std::string contents("line 1\nline 2\0binary\n", 21);
  WriteFileAtomic(dir / "out.txt", contents);
  EXPECT_EQ(Slurp(dir / "out.txt"), contents);
  EXPECT_EQ(CountEntries(dir), 1);
}

TEST(AtomicFile, ReplacesAnExistingFile) {
  const fs::path dir = TmpDir("replace");
  WriteFileAtomic(dir / "out.txt", "old, longer contents");
  WriteFileAtomic(dir / "out.txt", "new");
  EXPECT_EQ(Slurp(dir / "out.txt"), "new");
  EXPECT_EQ(CountEntries(dir), 1);
}

TEST(AtomicFile, CreatesMissingFolders) {
  const fs::path dir = TmpDir("folders");
  WriteFileAtomic(dir / "a" / "b" / "out.txt", "x");
  EXPECT_EQ(Slurp(dir / "a" / "b" / "out.txt"), "x");
}

TEST(AtomicFile, WriteEmptyFile) {
  const fs::path dir = TmpDir("empty");
  WriteFileAtomic(dir / "empty.txt", "");
  EXPECT_TRUE(fs::is_regular_file(dir / "empty.txt"));
  EXPECT_EQ(fs::file_size(dir / "empty.txt"), 0u);
}

TEST(AtomicFile, TempPathIsHiddenInSameFolderWithSameExtension) {
  const fs::path target = fs::path("some") / "folder" / "frame.png";
  const fs::path a = AtomicTempPath(target);
  const fs::path b = AtomicTempPath(target);
  EXPECT_EQ(a.parent_path(), target.parent_path());
  EXPECT_EQ(a.extension(), ".png");
  EXPECT_EQ(a.filename().string().front(), '.');
  EXPECT_NE(a, b);
}

TEST(AtomicFile, WithWriterRenamesTheWritersFile) {
  const fs::path dir = TmpDir("with");
  fs::path seen;
  WriteFileAtomicWith(dir / "out.csv", [&](const fs::path& tmp) {
    seen = tmp;
    EXPECT_FALSE(fs::exists(dir / "out.csv"));  // not visible while being written
    std::ofstream(tmp) << "a,b\n";
  });
  EXPECT_EQ(seen.extension(), ".csv");
  EXPECT_FALSE(fs::exists(seen));
  EXPECT_EQ(Slurp(dir / "out.csv"), "a,b\n");
}

TEST(AtomicFile, ThrowingWriterLeavesTargetUntouched) {
  const fs::path dir = TmpDir("throw");
  WriteFileAtomic(dir / "out.txt", "original");
  EXPECT_THROW(WriteFileAtomicWith(dir / "out.txt",
                                   [](const fs::path& tmp) {
                                     std::ofstream(tmp) << "half writ";
                                     throw std::runtime_error("disk on fire");
                                   }),
               std::runtime_error);
  EXPECT_EQ(Slurp(dir / "out.txt"), "original");
  EXPECT_EQ(CountEntries(dir), 1);
}

TEST(AtomicFile, WriterThatCreatesNothingIsAnError) {
  const fs::path dir = TmpDir("nothing");
  try {
    WriteFileAtomicWith(dir / "out.png", [](const fs::path&) {});
    FAIL() << "expected skelcap::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("out.png"), std::string::npos) << e.what();
  }
  EXPECT_EQ(CountEntries(dir), 0);
}

TEST(AtomicFile, UnwritableFolderIsAnErrorNamingThePath) {
  const fs::path dir = TmpDir("unwritable");
  WriteFileAtomic(dir / "file", "I am a file, not a folder");
  try {
    WriteFileAtomic(dir / "file" / "out.txt", "x");
    FAIL() << "expected skelcap::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "file" / "out.txt").string()), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(WriteFileAtomic(dir / "", "x"), Error);
}

TEST(AtomicFileWriter, PiecesLargerAndSmallerThanTheBufferGiveTheWholeText) {
  const fs::path dir = TmpDir("writer");
  WriteFileAtomic(dir / "out.txt", "old");
  std::string expected;
  {
    AtomicFileWriter w(dir / "out.txt", 16);
    for (int i = 0; i < 50; ++i) {
      const std::string piece =
          std::string(static_cast<size_t>(i % 37), static_cast<char>('a' + i % 26)) + "\n";
      w.Append(piece);
      expected += piece;
      // Nothing visible before Commit().
      if (i == 25) {
        EXPECT_EQ(Slurp(dir / "out.txt"), "old");
      }
    }
    EXPECT_EQ(w.bytes(), expected.size());
    w.Commit();
    EXPECT_THROW(w.Append("x"), Error);
    EXPECT_THROW(w.Commit(), Error);
  }
  EXPECT_EQ(Slurp(dir / "out.txt"), expected);
  EXPECT_EQ(CountEntries(dir), 1);
}

TEST(AtomicFileWriter, WithoutCommitTheTargetIsUntouchedAndNoTemporaryRemains) {
  const fs::path dir = TmpDir("writer_abandoned");
  WriteFileAtomic(dir / "out.txt", "old");
  try {
    AtomicFileWriter w(dir / "out.txt", 8);
    w.Append("a long piece of new text that spills to the temporary file");
    throw std::runtime_error("stopped");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(Slurp(dir / "out.txt"), "old");
  EXPECT_EQ(CountEntries(dir), 1);
  {
    AtomicFileWriter empty(dir / "empty.txt");
    empty.Commit();
  }
  EXPECT_EQ(Slurp(dir / "empty.txt"), "");
  EXPECT_THROW(AtomicFileWriter(dir / "out.txt" / "x"), Error);
}

}  // namespace
}  // namespace skelcap
