#include <mtk/error.hpp>
#include <mtk/io.hpp>
#include <mtk/plugin/registry.hpp>

#include "test_support.hpp"

namespace mtk {
namespace {

using test::read_file;
using test::temp_dir;
using test::write_file;

TEST(FileOutputSink, NothingAppearsUntilCommit) {
  auto dir = temp_dir();
  auto path = dir / "out.txt";
  {
    FileOutputSink sink(path);
    sink.stream() << "half written";
    EXPECT_FALSE(std::filesystem::exists(path));
  }  // destroyed without commit: a failed export
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::is_empty(dir)) << "temporary file left behind";
}

TEST(FileOutputSink, AnExistingFileSurvivesAFailedWrite) {
  auto path = temp_dir() / "keep.txt";
  write_file(path, "precious");
  {
    FileOutputSink sink(path);
    sink.stream() << "garbage";
  }
  EXPECT_EQ(read_file(path), "precious");
}

TEST(FileOutputSink, CommitWritesMainAndSiblingTogether) {
  auto dir = temp_dir();
  FileOutputSink sink(dir / "a.csv");
  sink.stream() << "main";
  sink.sibling(dir / "a_hierarchy.csv") << "side";
  sink.commit();
  EXPECT_EQ(read_file(dir / "a.csv"), "main");
  EXPECT_EQ(read_file(dir / "a_hierarchy.csv"), "side");
}

// Missing folders on the way to an output are made; a write that is never committed
// takes them away again, and a file where a folder should be is an error naming it.
TEST(FileOutputSink, MissingFoldersAreMadeAndGoneAgainIfTheWriteFails) {
  const auto dir = temp_dir();
  {
    FileOutputSink sink(dir / "no" / "such" / "x.bvh");
    sink.stream() << "x";
    EXPECT_TRUE(std::filesystem::is_directory(dir / "no" / "such"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "no")) << "an uncommitted write leaves no folder behind";
  {
    FileOutputSink sink(dir / "new" / "deeper" / "x.bvh");
    sink.stream() << "x";
    sink.commit();
  }
  EXPECT_EQ(read_file(dir / "new" / "deeper" / "x.bvh"), "x");
  write_file(dir / "plain", "a file");
  auto path = dir / "plain" / "x.bvh";
  Error e = test::error_of([&] {
    FileOutputSink sink(path);
    sink.stream() << "x";
  });
  EXPECT_EQ(e.code(), ErrorCode::io);
  EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
}

TEST(InputSource, MissingFileIsAnIoErrorNamingIt) {
  Error e = test::error_of([] { InputSource::from_file("/definitely/not/here.bvh"); });
  EXPECT_EQ(e.code(), ErrorCode::io);
  EXPECT_EQ(std::string(e.what()), "/definitely/not/here.bvh: cannot open: No such file or directory");
}

TEST(InputSource, DirectoryIsRefused) {
  Error e = test::error_of([] { InputSource::from_file(temp_dir()); });
  EXPECT_NE(e.message().find("is a directory"), std::string::npos);
}

TEST(InputSource, FileMemoryAndEmptyFileReadTheSame) {
  auto path = temp_dir() / "x.BVH";
  write_file(path, "HIERARCHY\n");
  InputSource file = InputSource::from_file(path);
  EXPECT_EQ(file.bytes(), "HIERARCHY\n");
  EXPECT_EQ(file.extension(), "bvh");
  file.release(0, 1 << 20);  // a hint only; the bytes stay readable
  EXPECT_EQ(file.bytes(), "HIERARCHY\n");
  auto empty = temp_dir() / "empty.bvh";
  write_file(empty, "");
  EXPECT_TRUE(InputSource::from_file(empty).bytes().empty());
  EXPECT_EQ(InputSource::from_memory("abc", "m.amc").extension(), "amc");
}

TEST(InputSource, AFileCutShortWhileMappedReadsZerosAndSaysSoInsteadOfSigbus) {
  // Another program truncating a mapped input used to end mtk with SIGBUS (exit 135).
  const auto path = temp_dir() / "big.bvh";
  write_file(path, std::string(1 << 20, 'x'));
  InputSource source = InputSource::from_file(path);
  EXPECT_FALSE(source.cut_short_while_read());
  std::filesystem::resize_file(path, 4096);
  const std::string_view bytes = source.bytes();
  EXPECT_EQ(bytes[100], 'x') << "the first page is still the file's";
  EXPECT_EQ(bytes[512 * 1024], '\0') << "a lost page reads as zeros";
  EXPECT_TRUE(source.cut_short_while_read());
  // Through the registry, the import fails with that reason.
  write_file(path, std::string(1 << 20, 'x'));
  InputSource again = InputSource::from_file(path);
  std::filesystem::resize_file(path, 0);
  CollectedDiagnostics d;
  Error e = test::error_of([&] { test::registry().read(test::registry().importer_for(again, "bvh"), again, {}, d); });
  EXPECT_EQ(e.code(), ErrorCode::io);
  EXPECT_NE(e.message().find("cut short by another program while mtk read it"), std::string::npos) << e.what();
}

TEST(InputSource, AFileThatSaysItIsEmptyButStreamsIsReadOnlyUpToABound) {
  // /proc/self/pagemap states size 0 and never ends: it was read until bad_alloc.
  Error e = test::error_of([] { InputSource::from_file("/proc/self/pagemap"); });
  EXPECT_EQ(e.code(), ErrorCode::bad_input);
  EXPECT_NE(e.message().find("stopped reading after 16 MB from a file whose size is stated as 0"), std::string::npos) << e.what();
  // A file in /proc that does end reads whole.
  EXPECT_FALSE(InputSource::from_file("/proc/self/status").bytes().empty());
}

}  // namespace
}  // namespace mtk
