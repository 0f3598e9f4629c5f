#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "nuno/learner/files.hpp"
#include "error_message.hpp"

namespace nuno::learner {
namespace {

namespace fs = std::filesystem;
using testing::message_of;

class FilesTest : public ::testing::Test {
 protected:
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }

  static std::string read(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  // Every name in the folder: a partial file left behind would show up here.
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& entry : fs::directory_iterator(dir)) out.push_back(entry.path().filename().string());
    return out;
  }

  fs::path dir = fs::temp_directory_path() / ("nuno_files_test_" + std::to_string(::getpid()));
};

TEST_F(FilesTest, ReplacesTheFileWholeAndLeavesNothingBeside) {
  const fs::path file = dir / "metrics.csv";
  write_file_whole(file, "iteration,score\n1,0.5\n");
  write_file_whole(file, std::string("iteration,score\n\0binary", 23));
  EXPECT_EQ(read(file), std::string("iteration,score\n\0binary", 23));
  EXPECT_EQ(names(), std::vector<std::string>{"metrics.csv"});
}

TEST_F(FilesTest, RemovesThePartialFilesOfProcessesNoLongerRunningAndNoOthers) {
  const pid_t gone = ::fork();  // a process that has ended: its PID is free
  if (gone == 0) ::_exit(0);
  ASSERT_GT(gone, 0);
  ASSERT_EQ(::waitpid(gone, nullptr, 0), gone);
  const fs::path file = dir / "curves.png";
  const std::string dead = "curves.png.partial-" + std::to_string(gone);
  const std::string running = "curves.png.partial-" + std::to_string(::getppid());  // the test runner's parent
  for (const auto& name : {dead, running, std::string("curves.png.partial-x1"),
                           "summary.csv.partial-" + std::to_string(gone)})
    std::ofstream(dir / name) << "half";
  write_file_whole(file, "png");
  auto left = names();
  std::vector<std::string> kept = {"curves.png", running, "curves.png.partial-x1",
                                   "summary.csv.partial-" + std::to_string(gone)};
  std::sort(left.begin(), left.end());
  std::sort(kept.begin(), kept.end());
  EXPECT_EQ(left, kept);
}

TEST_F(FilesTest, AWriterThatThrowsLeavesTheOldFileAndNoPartialFile) {
  const fs::path file = dir / "trainer.txt";
  write_file_whole(file, "old\n");
  EXPECT_EQ(message_of([&] {
              write_file_whole(file, [](std::ostream& out) {
                out << "half of the new";
                throw std::runtime_error("the writer failed");
              });
            }),
            "the writer failed");
  EXPECT_EQ(read(file), "old\n");
  EXPECT_EQ(names(), std::vector<std::string>{"trainer.txt"});
}

TEST_F(FilesTest, AFailedStreamLeavesTheOldFileAndSaysWhatToCheck) {
  const fs::path file = dir / "demos.bin";
  write_file_whole(file, "old");
  // What a full disk does to an ofstream: the stream goes bad part-way.
  const auto msg = message_of([&] {
    write_file_whole(file, [](std::ostream& out) {
      out << "half";
      out.setstate(std::ios::badbit);
    });
  });
  EXPECT_NE(msg.find("demos.bin"), std::string::npos) << msg;
  EXPECT_NE(msg.find("free space"), std::string::npos) << msg;
  EXPECT_EQ(read(file), "old");
  EXPECT_EQ(names(), std::vector<std::string>{"demos.bin"});
}

TEST_F(FilesTest, NamesTheFolderItCannotWriteInAndTheFix) {
  const auto msg = message_of([&] { write_file_whole(dir / "no" / "such" / "summary.csv", "x"); });
  EXPECT_NE(msg.find("cannot write"), std::string::npos) << msg;
  EXPECT_NE(msg.find("summary.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("fix:"), std::string::npos) << msg;
}

TEST_F(FilesTest, RefusesToReplaceAFolderAndLeavesIt) {
  fs::create_directories(dir / "curves.png" / "inside");
  const auto msg = message_of([&] { write_file_whole(dir / "curves.png", "png"); });
  EXPECT_NE(msg.find("cannot replace"), std::string::npos) << msg;
  EXPECT_TRUE(fs::is_directory(dir / "curves.png" / "inside"));
  EXPECT_EQ(names(), std::vector<std::string>{"curves.png"});
}

}  // namespace
}  // namespace nuno::learner
