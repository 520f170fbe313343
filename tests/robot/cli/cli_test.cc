// The fbn program as a user runs it: exit codes, messages, and nothing written on bad input.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "tests/robot/run_fbn.h"

namespace {

namespace fs = std::filesystem;

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
constexpr int kMinBadScenes = 15;

using Result = fbn::test::FbnRun;
using fbn::test::RunFbn;

fs::path FreshTempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("fbn_cli_test_" + std::to_string(getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

bool IsEmptyDir(const fs::path& dir) { return fs::is_empty(dir); }

TEST(Cli, HelpAndVersionExitZero) {
  for (const char* args : {"--help", "--version", "scene --help", "scene check --help",
                           "render --help", "simulate --help", "drive --help"}) {
    const Result r = RunFbn(args);
    EXPECT_EQ(r.exit_code, kExitOk) << args << "\n" << r.output;
    EXPECT_FALSE(r.output.empty()) << args;
  }
}

TEST(Cli, BadArgumentsExitTwo) {
  for (const char* args : {"", "frobnicate", "render", "render /nonexistent.yaml --out /tmp/x",
                           "scene check /nonexistent.yaml", "drive --robot b12 \"translate 1\"",
                           "drive --robot sim:/nonexistent.yaml \"translate 1\""}) {
    const Result r = RunFbn(args);
    EXPECT_EQ(r.exit_code, kExitBadInput) << "fbn " << args << "\n" << r.output;
  }
}

TEST(Cli, EveryLibrarySceneChecksOk) {
  int count = 0;
  std::string args = "scene check";
  for (const auto& entry : fs::directory_iterator(fs::path(FBN_SOURCE_DIR) / "scenes")) {
    if (entry.path().extension() != ".yaml") continue;
    args += " " + entry.path().string();
    ++count;
  }
  EXPECT_GE(count, 12);
  const Result r = RunFbn(args);
  EXPECT_EQ(r.exit_code, kExitOk) << r.output;
}

// Each tests/data/bad_scenes/*.yaml starts with "# expect: LINE: KEY[; LINE: KEY ...]". Rendering
// it must exit 2 with one message naming FILE:LINE: and KEY for every entry, and must leave the
// output folder untouched.
TEST(Cli, MalformedScenesExitTwoNameFileLineKeyAndWriteNothing) {
  const fs::path bad_dir = fs::path(FBN_SOURCE_DIR) / "tests" / "data" / "bad_scenes";
  const fs::path out_root = FreshTempDir("bad_scenes");
  int count = 0;
  for (const auto& entry : fs::directory_iterator(bad_dir)) {
    if (entry.path().extension() != ".yaml") continue;
    std::ifstream in(entry.path());
    std::string first;
    std::getline(in, first);
    const std::string kHeader = "# expect:";
    ASSERT_EQ(first.rfind(kHeader, 0), 0u)
        << entry.path() << ": first line must be '# expect: LINE: KEY'";
    std::vector<std::pair<std::string, std::string>> expected;  // (FILE:LINE:, KEY)
    std::stringstream entries(first.substr(kHeader.size()));
    for (std::string item; std::getline(entries, item, ';');) {
      int line = 0;
      int consumed = 0;
      ASSERT_EQ(std::sscanf(item.c_str(), " %d: %n", &line, &consumed), 1)
          << entry.path() << ": bad entry " << item;
      std::string key = item.substr(static_cast<std::size_t>(consumed));
      while (!key.empty() && std::isspace(static_cast<unsigned char>(key.back()))) key.pop_back();
      ASSERT_FALSE(key.empty()) << entry.path() << ": entry without a key: " << item;
      expected.emplace_back(entry.path().string() + ":" + std::to_string(line) + ":", key);
    }
    const std::string file = entry.path().string();
    const fs::path out = out_root / entry.path().stem();
    for (const std::string& cmd :
         {"render " + file + " --out " + out.string(), "scene check " + file}) {
      const Result r = RunFbn(cmd);
      EXPECT_EQ(r.exit_code, kExitBadInput) << "fbn " << cmd << "\n" << r.output;
      for (const auto& [where, key] : expected) {
        EXPECT_NE(r.output.find(where), std::string::npos)
            << "fbn " << cmd << ": message does not name " << where << "\n"
            << r.output;
        EXPECT_NE(r.output.find(key), std::string::npos)
            << "fbn " << cmd << ": message does not name " << key << "\n"
            << r.output;
      }
    }
    EXPECT_FALSE(fs::exists(out)) << out << " was written for a bad scene";
    ++count;
  }
  EXPECT_GE(count, kMinBadScenes);
  EXPECT_TRUE(IsEmptyDir(out_root)) << "something was written under " << out_root;
  fs::remove_all(out_root.parent_path());
}

TEST(Cli, DrivePrintsOdometryAfterEachStep) {
  const std::string scene = std::string(FBN_SOURCE_DIR) + "/scenes/empty_room.yaml";
  const Result r = RunFbn("drive --robot sim:" + scene + " \"translate 0.5; rotate 90deg\"");
  EXPECT_EQ(r.exit_code, kExitOk) << r.output;
  EXPECT_NE(r.output.find("[1/2] done"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[2/2] done"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("90.00 deg"), std::string::npos) << r.output;
}

TEST(Cli, BadMotionScriptExitsTwoAndWritesNothing) {
  const fs::path out = FreshTempDir("bad_motion") / "out";
  const std::string scene = std::string(FBN_SOURCE_DIR) + "/scenes/paper_room.yaml";
  const Result r =
      RunFbn("render " + scene + " --motion \"rotate 90; translate 0.05\" --out " + out.string());
  EXPECT_EQ(r.exit_code, kExitBadInput) << r.output;
  EXPECT_NE(r.output.find("step 1"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace

namespace {

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The same scene and seed, rendered by two runs of the program, give the same bytes in every
// image, depth and flow file; another seed gives another image.
TEST(Cli, SameSceneAndSeedGiveByteIdenticalFiles) {
  const fs::path root = FreshTempDir("determinism");
  const std::string scene = std::string(FBN_SOURCE_DIR) + "/scenes/paper_room.yaml";
  const std::string motion = " --motion \"rotate -90deg; translate 0.05; rotate 90deg\"";
  for (const char* run : {"a", "b"}) {
    const Result r = RunFbn("render " + scene + motion + " --out " + (root / run).string());
    ASSERT_EQ(r.exit_code, kExitOk) << r.output;
  }
  const Result other =
      RunFbn("render " + scene + motion + " --seed 99 --out " + (root / "c").string());
  ASSERT_EQ(other.exit_code, kExitOk) << other.output;
  for (const char* file : {"before/image.png", "before/depth_mm.png", "before/depth_m.tiff",
                           "before/labels.png", "after/image.png", "after/depth_mm.png",
                           "after/depth_m.tiff", "flow_gt.flo", "occlusion.png", "motion.json"}) {
    const std::string a = ReadBytes(root / "a" / file);
    ASSERT_FALSE(a.empty()) << file;
    EXPECT_EQ(a, ReadBytes(root / "b" / file)) << file << " differs between identical runs";
  }
  EXPECT_NE(ReadBytes(root / "a" / "before/image.png"), ReadBytes(root / "c" / "before/image.png"))
      << "a different noise seed must change the image";
  EXPECT_EQ(ReadBytes(root / "a" / "flow_gt.flo"), ReadBytes(root / "c" / "flow_gt.flo"))
      << "the noise seed must not change the geometry";
  fs::remove_all(root.parent_path());
}

}  // namespace

namespace {

/// `fbn b12-emulator --link LINK` as a child process; killed (by its pid) and reaped on scope
/// exit.
class EmulatorProcess {
 public:
  explicit EmulatorProcess(const fs::path& link) {
    pid_ = fork();
    if (pid_ == 0) {
      const std::string link_text = link.string();
      execl(FBN_BINARY_PATH, FBN_BINARY_PATH, "b12-emulator", "--link", link_text.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~EmulatorProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
  }
  EmulatorProcess(const EmulatorProcess&) = delete;
  EmulatorProcess& operator=(const EmulatorProcess&) = delete;
  bool started() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
};

constexpr auto kEmulatorStartTimeout = std::chrono::seconds(20);

}  // namespace

TEST(Cli, DriveThroughTheB12EmulatorOnAPty) {
  const fs::path link = FreshTempDir("b12") / "tty";
  {
    EmulatorProcess emulator(link);
    ASSERT_TRUE(emulator.started());
    const auto deadline = std::chrono::steady_clock::now() + kEmulatorStartTimeout;
    while (!fs::is_symlink(link) && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ASSERT_TRUE(fs::is_symlink(link)) << "the emulator did not make " << link;
    const Result r =
        RunFbn("drive --robot b12:" + link.string() + " \"translate 0.2; rotate 90deg\"");
    EXPECT_EQ(r.exit_code, kExitOk) << r.output;
    EXPECT_NE(r.output.find("[1/2] done     odometry (0.2000, 0.0000) m"), std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("[2/2] done"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("90.00 deg"), std::string::npos) << r.output;
  }
  EXPECT_FALSE(fs::exists(fs::symlink_status(link))) << "the emulator removes its link on exit";
  EXPECT_EQ(RunFbn("drive --robot b12:" + link.string() + " \"translate 0.1\"").exit_code, 1)
      << "no line: a hardware failure, not bad input";
  fs::remove_all(link.parent_path().parent_path());
}
