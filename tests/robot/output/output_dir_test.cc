// OutputDir and OutputFile (robot/output/output_dir.h): whole or nothing, locked, replaced whole,
// never destroying what fbn did not write; and the cleanup of robot/output/exit_cleanup.h on a
// signal and on SIGKILL.
#include "robot/output/output_dir.h"

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "robot/common/input_error.h"
#include "robot/output/exit_cleanup.h"
#include "tests/robot/fbn_process.h"

namespace fbn::robot {
namespace {

namespace fs = std::filesystem;
using fbn::test::FreshTestDir;
using fbn::test::TreeListing;

/// How long the reaper may take to clean after its process died (it starts at once; the bound
/// leaves room for a loaded machine).
constexpr double kReaperDeadline_s = 5.0;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void WriteTextFile(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

TEST(OutputDir, CommitPutsEveryFileInPlaceAndLeavesNothingBeside) {
  const fs::path dir = FreshTestDir("output_commit");
  {
    OutputDir out(dir / "a" / "b" / "result");
    out.Write("x.txt", "x");
    out.Write("sub/deeper/y.txt", "y");
    out.Commit();
  }
  EXPECT_EQ(ReadText(dir / "a/b/result/x.txt"), "x");
  EXPECT_EQ(ReadText(dir / "a/b/result/sub/deeper/y.txt"), "y");
  EXPECT_TRUE(fs::is_regular_file(dir / "a/b/result" / kOutputMarker));
  EXPECT_EQ(
      TreeListing(dir / "a/b"),
      (std::set<std::string>{"result", "result/x.txt", "result/sub", "result/sub/deeper",
                             "result/sub/deeper/y.txt", "result/" + std::string(kOutputMarker)}));
}

TEST(OutputDir, WithoutCommitNothingIsLeftNotEvenTheFoldersItMade) {
  const fs::path dir = FreshTestDir("output_abandon");
  {
    OutputDir out(dir / "made" / "for" / "it");
    out.Write("x.txt", "x");
  }
  EXPECT_TRUE(TreeListing(dir).empty()) << *TreeListing(dir).begin();
}

TEST(OutputDir, ARerunReplacesThePreviousResultWhole) {
  const fs::path dir = FreshTestDir("output_rerun");
  const fs::path target = dir / "result";
  {
    OutputDir first(target);
    first.Write("old.txt", "old");
    first.Write("shared.txt", "first");
    first.Commit();
  }
  {
    OutputDir second(target);
    second.Write("shared.txt", "second");
    second.Commit();
  }
  EXPECT_EQ(TreeListing(target), (std::set<std::string>{"shared.txt", std::string(kOutputMarker)}));
  EXPECT_EQ(ReadText(target / "shared.txt"), "second");
  EXPECT_EQ(TreeListing(dir).size(), 3u) << "only result/, its file and its marker";
}

TEST(OutputDir, AFolderFbnDidNotWriteIsRefusedAndLeftAsItWas) {
  const fs::path dir = FreshTestDir("output_foreign");
  fs::create_directories(dir / "mine");
  WriteTextFile(dir / "mine/thesis.tex", "precious");
  try {
    OutputDir out(dir / "mine");
    FAIL() << "a folder holding the user's files was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("thesis.tex"), std::string::npos) << e.what();
  }
  EXPECT_EQ(TreeListing(dir), (std::set<std::string>{"mine", "mine/thesis.tex"}));
  EXPECT_EQ(ReadText(dir / "mine/thesis.tex"), "precious");
}

TEST(OutputDir, AnEmptyFolderIsFilled) {
  const fs::path dir = FreshTestDir("output_empty");
  fs::create_directories(dir / "empty");
  {
    OutputDir out(dir / "empty");
    out.Write("x.txt", "x");
    out.Commit();
  }
  EXPECT_EQ(ReadText(dir / "empty/x.txt"), "x");
}

TEST(OutputDir, ASecondWriterOfTheSameFolderIsRefusedNamingIt) {
  const fs::path dir = FreshTestDir("output_locked");
  OutputDir first(dir / "result");
  try {
    OutputDir second(dir / "result");
    FAIL() << "two writers of one folder";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("result"), std::string::npos) << message;
    EXPECT_NE(message.find("pid " + std::to_string(getpid())), std::string::npos) << message;
  }
  first.Write("x.txt", "x");
  first.Commit();
  EXPECT_EQ(ReadText(dir / "result/x.txt"), "x");
  // The lock went with the commit: the folder can be written again.
  OutputDir third(dir / "result");
  third.Commit();
  EXPECT_FALSE(fs::exists(dir / "result/x.txt"));
}

TEST(OutputDir, ADanglingSymbolicLinkIsBadInput) {
  const fs::path dir = FreshTestDir("output_dangling");
  fs::create_symlink(dir / "nowhere" / "at_all", dir / "link");
  EXPECT_THROW(OutputDir(dir / "link"), InputError);
  EXPECT_TRUE(fs::is_symlink(dir / "link"));
  EXPECT_EQ(TreeListing(dir), (std::set<std::string>{"link"}));
}

TEST(OutputDir, ALinkToAFolderWritesIntoThatFolder) {
  const fs::path dir = FreshTestDir("output_link");
  fs::create_directories(dir / "real");
  fs::create_directory_symlink(dir / "real", dir / "link");
  {
    OutputDir out(dir / "link");
    out.Write("x.txt", "x");
    out.Commit();
  }
  EXPECT_TRUE(fs::is_symlink(dir / "link"));
  EXPECT_EQ(ReadText(dir / "real/x.txt"), "x");
}

TEST(OutputDir, AFileWhereTheFolderShouldBeIsBadInput) {
  const fs::path dir = FreshTestDir("output_file_there");
  WriteTextFile(dir / "result", "a file");
  EXPECT_THROW(OutputDir(dir / "result"), InputError);
  EXPECT_EQ(ReadText(dir / "result"), "a file");
}

TEST(OutputDir, TheWorkingFolderIsReplacedInPlace) {
  const fs::path dir = FreshTestDir("output_cwd");
  fs::create_directories(dir / "here");
  const fs::path before = fs::current_path();
  fs::current_path(dir / "here");
  struct stat original {};
  ASSERT_EQ(stat(".", &original), 0);
  {
    OutputDir out(".");
    out.Write("x.txt", "x");
    out.Commit();
  }
  {
    OutputDir out(".");  // the second time a previous result is replaced
    out.Write("y.txt", "y");
    out.Commit();
  }
  struct stat after {};
  ASSERT_EQ(stat(".", &after), 0);
  fs::current_path(before);
  EXPECT_EQ(original.st_ino, after.st_ino) << "the working folder itself was replaced";
  EXPECT_EQ(TreeListing(dir / "here"),
            (std::set<std::string>{"y.txt", std::string(kOutputMarker)}));
}

TEST(OutputFile, IsReplacedWholeAndRefusesAFolderOrADevice) {
  const fs::path dir = FreshTestDir("output_file");
  {
    OutputFile out(dir / "sub" / "f.txt");
    out.Commit("one");
  }
  {
    OutputFile out(dir / "sub" / "f.txt");
    out.Commit("two");
  }
  EXPECT_EQ(ReadText(dir / "sub/f.txt"), "two");
  EXPECT_EQ(TreeListing(dir), (std::set<std::string>{"sub", "sub/f.txt"}));
  EXPECT_THROW(OutputFile(dir / "sub"), InputError);
  EXPECT_THROW(OutputFile("/dev/null"), InputError);
  { OutputFile abandoned(dir / "new" / "g.txt"); }
  EXPECT_EQ(TreeListing(dir), (std::set<std::string>{"sub", "sub/f.txt"}));
}

TEST(ExitCleanup, RemoveTreeNowRemovesNestedFoldersButNotWhatALinkPointsTo) {
  const fs::path dir = FreshTestDir("remove_tree");
  fs::create_directories(dir / "keep");
  WriteTextFile(dir / "keep/k.txt", "k");
  fs::create_directories(dir / "tree/a/b/c");
  WriteTextFile(dir / "tree/a/b/c/f.txt", "f");
  WriteTextFile(dir / "tree/top.txt", "t");
  fs::create_directory_symlink(dir / "keep", dir / "tree/a/link_to_keep");
  EXPECT_TRUE(RemoveTreeNow((dir / "tree").c_str()));
  EXPECT_FALSE(fs::exists(dir / "tree"));
  EXPECT_EQ(ReadText(dir / "keep/k.txt"), "k");
  EXPECT_TRUE(RemoveTreeNow((dir / "tree").c_str())) << "a missing path is not an error";
}

/// In a child process: an output staged, then `signal` sent to itself. Returns the wait status.
int StageThenDie(const fs::path& target, int signal_number) {
  const pid_t pid = fork();
  if (pid == 0) {
    InstallSignalCleanup();
    OutputDir out(target);
    out.Write("cycles/01/x.txt", "x");
    kill(getpid(), signal_number);
    pause();
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

bool EmptyWithin(const fs::path& dir, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!TreeListing(dir).empty()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

TEST(ExitCleanup, ATerminatingSignalRemovesTheStagingBeforeTheProcessEnds) {
  for (const int s : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) {
    const fs::path dir = FreshTestDir("signal_" + std::to_string(s));
    const int status = StageThenDie(dir / "made" / "out", s);
    ASSERT_TRUE(WIFSIGNALED(status)) << "signal " << s;
    EXPECT_EQ(WTERMSIG(status), s) << "the process ends by the signal it got";
    EXPECT_TRUE(TreeListing(dir).empty())
        << "signal " << s << " left " << *TreeListing(dir).begin();
  }
}

TEST(ExitCleanup, AfterSigkillTheReaperRemovesTheStaging) {
  const fs::path dir = FreshTestDir("sigkill");
  const int status = StageThenDie(dir / "made" / "out", SIGKILL);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  EXPECT_TRUE(EmptyWithin(dir, kReaperDeadline_s)) << "left " << *TreeListing(dir).begin();
}

}  // namespace
}  // namespace fbn::robot
